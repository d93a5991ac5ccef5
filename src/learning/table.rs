//! Reading numeric CSV tables by column name, with errors that name the file, the row and the
//! column. Shared by the demonstration loader and the `gmr` query reader.

use std::path::Path;

use crate::error::InputError;

/// A numeric table read from a CSV file: the requested columns, in the requested order.
pub(crate) struct Table {
    /// One entry per data row: the values of the requested columns.
    pub rows: Vec<Vec<f64>>,
}

/// Reads `path` as CSV with a header line and returns the `columns` (looked up by name; other
/// columns are ignored) of every data row. `what` names the kind of file in messages, e.g.
/// "demonstration". Every value must parse as a finite number.
pub(crate) fn read_numeric_csv(
    path: &Path,
    columns: &[&str],
    what: &str,
) -> Result<Table, InputError> {
    let expected = columns.join(",");
    let bytes = crate::error::read_text(path, what)?.into_bytes();
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(InputError::new(
            path,
            format!("the {what} file is empty: expected a header line `{expected}` and data rows"),
        ));
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let header = reader
        .headers()
        .map_err(|e| {
            InputError::at(
                path,
                "line 1 (header)",
                format!("cannot read the header: {e}"),
            )
        })?
        .clone();
    let mut index = Vec::with_capacity(columns.len());
    let mut missing = Vec::new();
    for &name in columns {
        match header.iter().position(|h| h == name) {
            Some(i) => index.push(i),
            None => missing.push(format!("`{name}`")),
        }
    }
    if !missing.is_empty() {
        return Err(InputError::at(
            path,
            "line 1 (header)",
            format!(
                "missing column(s) {}; expected the columns `{expected}`",
                missing.join(", ")
            ),
        ));
    }
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let row_number = rows.len() + 1;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let place = match e.position() {
                    Some(p) => format!("row {row_number} (line {})", p.line()),
                    None => format!("row {row_number}"),
                };
                let message = match e.kind() {
                    csv::ErrorKind::UnequalLengths {
                        expected_len, len, ..
                    } => {
                        format!("the row has {len} fields but the header has {expected_len}")
                    }
                    _ => format!("cannot read the row: {e}"),
                };
                return Err(InputError::at(path, place, message));
            }
        }
        let line = record
            .position()
            .map_or(row_number as u64 + 1, |p| p.line());
        let mut values = Vec::with_capacity(columns.len());
        for (&i, &name) in index.iter().zip(columns) {
            let text = record.get(i).unwrap_or("");
            let place = || format!("row {row_number} (line {line}), column {name}");
            let value: f64 = text
                .parse()
                .map_err(|_| InputError::at(path, place(), format!("`{text}` is not a number")))?;
            if !value.is_finite() {
                return Err(InputError::at(
                    path,
                    place(),
                    format!("`{text}` is not a finite number"),
                ));
            }
            values.push(value);
        }
        rows.push(values);
    }
    if rows.is_empty() {
        return Err(InputError::new(
            path,
            format!("the {what} file has a header but no data rows"),
        ));
    }
    Ok(Table { rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Table, InputError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, text).unwrap();
        read_numeric_csv(&path, &["a", "b"], "test")
    }

    #[test]
    fn reads_columns_by_name_in_requested_order() {
        let t = read("b, c ,a\n1,2,3\n4,5,6\n").unwrap();
        assert_eq!(t.rows, vec![vec![3.0, 1.0], vec![6.0, 4.0]]);
    }

    #[test]
    fn names_row_line_and_column_of_a_bad_value() {
        let e = read("a,b\n1,2\n3,x\n").err().unwrap();
        assert_eq!(e.place, "row 2 (line 3), column b");
        assert!(e.message.contains("`x` is not a number"), "{}", e.message);
        let e = read("a,b\n1,NaN\n").err().unwrap();
        assert_eq!(e.place, "row 1 (line 2), column b");
        assert!(e.message.contains("not a finite number"));
    }

    #[test]
    fn refuses_short_rows_and_empty_tables() {
        let e = read("a,b\n1,2\n3\n").err().unwrap();
        assert!(e.place.starts_with("row 2"), "{}", e.place);
        assert!(read("").err().unwrap().message.contains("empty"));
        assert!(
            read("a,b\n")
                .err()
                .unwrap()
                .message
                .contains("no data rows")
        );
    }
}

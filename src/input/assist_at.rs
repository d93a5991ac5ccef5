//! When a user asks for assistance: the `--assist-at` value (seconds, or `never`) and how
//! it overrides a user's own default, parsed once for every front end.

use crate::error::InputError;

/// When the assistance button is held, as a person gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AssistAt {
    /// Not given: the user's own default (`idle` and `inattentive` at 0 s, the others never).
    UserDefault,
    /// Never.
    Never,
    /// From this time on, s.
    From(f32),
}

impl AssistAt {
    /// Parses an optional `--assist-at`: a time in seconds (finite, ≥ 0) or `never`.
    pub fn parse(s: Option<&str>) -> Result<Self, InputError> {
        match s {
            None => Ok(AssistAt::UserDefault),
            Some("never") => Ok(AssistAt::Never),
            Some(t) => t
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .map(AssistAt::From)
                .ok_or_else(|| {
                    InputError::value(
                        "--assist-at",
                        format!("expected seconds ≥ 0 or `never`, got `{t}`"),
                    )
                }),
        }
    }

    /// The override [`super::UserSpec::parse`] takes: `None` keeps the user's default,
    /// `Some(None)` never asks, `Some(Some(t))` asks from `t` on.
    pub fn as_override(self) -> Option<Option<f32>> {
        match self {
            AssistAt::UserDefault => None,
            AssistAt::Never => Some(None),
            AssistAt::From(t) => Some(Some(t)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_seconds_never_and_nothing() {
        assert_eq!(AssistAt::parse(None).unwrap().as_override(), None);
        assert_eq!(
            AssistAt::parse(Some("never")).unwrap().as_override(),
            Some(None)
        );
        assert_eq!(AssistAt::parse(Some("2.5")).unwrap(), AssistAt::From(2.5));
        for bad in ["-1", "soon", "inf", "NaN"] {
            let e = AssistAt::parse(Some(bad)).unwrap_err();
            assert_eq!(e.place, "--assist-at");
        }
    }
}

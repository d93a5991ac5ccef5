//! Command-line front end: one module per subcommand. Only this binary uses `anyhow`.

pub mod run;

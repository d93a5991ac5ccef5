//! Command-line front end: one module per subcommand. Only this binary uses `anyhow`.

pub mod detect;
pub mod drive;
pub mod evaluate;
pub mod gmr;
pub mod inspect;
pub mod render;
pub mod run;
pub mod teach;
pub mod train;

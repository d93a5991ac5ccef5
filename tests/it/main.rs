//! The one integration-test binary (one link, one binary: see DESIGN.md). One module per concern.

mod blend;
mod scenes;
mod teach;
mod world;

//! Simulated sensors: the six side IR range sensors and the front depth camera.

pub mod depth;
pub mod ir;

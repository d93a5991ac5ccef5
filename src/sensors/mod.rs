//! Simulated sensors: the six side IR range sensors and the front depth camera, and a
//! planar laser scanner that only the Jackal preset fits (`lidar`).

pub mod depth;
pub mod ir;
pub mod lidar;

//! ROS 2 (cargo feature `ros2`): the blender on a real chair's topics (`ros2 bridge`) and
//! the simulator as a ROS 2 robot (`ros2 sim`), over DDS with ros2-client (pure Rust, on
//! RustDDS; no ROS installation needed), interoperable with ROS 2's DDS middlewares
//! (tested against Cyclone DDS, `tests/it/ros2.rs`).
//!
//! | file | concern |
//! |---|---|
//! | `msg.rs` | the ROS 2 messages as serde structs (CDR field order), always compiled |
//! | `joy.rs` | sensor_msgs/Joy → the user's command and the assistance toggle (`drive`'s mapping) |
//! | `sensing.rs` | LaserScan / PointCloud2 → d_l, d_f, d_r; the simulator's cloud → PointCloud2 |
//! | `depth.rs` | the depth camera's organised cloud ⇄ PointCloud2 (chair or optical frame) |
//! | `goal.rs` | the doorway goal without DDS: detector, tracker, odometry frame → PoseStamped |
//! | `bridge.rs` | the bridge's control law without DDS: staleness, arbitration, `blend()` |
//! | `dds.rs` | the node, typed publishers and subscriptions, QoS, ROS 2 naming (feature `ros2`) |
//! | `bridge_node.rs` | `ros2 bridge`'s loop on DDS (feature `ros2`) |
//! | `sim_node.rs` | `ros2 sim`: the [`crate::sim::Sim`] driven by `/cmd_vel`, publishing its sensors (feature `ros2`) |
//!
//! The message types, the Joy mapping, the sensing, the doorway goal and the bridge's law are plain code and
//! always built (and unit-tested) so that nothing of the control law hides behind the
//! feature; only the DDS files need it. Nothing in the simulation core depends on this
//! module.

pub mod bridge;
pub mod depth;
pub mod goal;
pub mod joy;
pub mod msg;
pub mod sensing;

#[cfg(feature = "ros2")]
pub mod bridge_node;
#[cfg(feature = "ros2")]
pub mod dds;
#[cfg(feature = "ros2")]
pub mod sim_node;

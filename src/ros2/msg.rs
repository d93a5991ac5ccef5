//! The ROS 2 messages the nodes speak, as plain serde structs in the field order of their
//! `.msg` definitions (ROS 2 Jazzy), so that CDR (which has no field names: each field is
//! written in order, aligned to its size) reads and writes them exactly as `rmw_cyclonedds`
//! and `rmw_fastrtps` do. No message generator is used: ros2-client does not ship these
//! packages, and a dozen hand-written structs checked byte by byte by the unit tests below
//! are smaller than a build step.
//!
//! Each type implements [`RosType`]: its package and name, from which ros2-client forms the
//! DDS type name (`sensor_msgs::msg::dds_::Joy_`).
//!
//! Two deviations from the obvious: `float64[36]` (the covariances of nav_msgs/Odometry) is a
//! fixed array, written without a length, and serde derives arrays only up to 32 elements,
//! so [`Covariance`] (de)serializes itself as a 36-tuple; and a PointCloud2's `uint8[] data`
//! goes through serde's byte-buffer calls ([`octets`]), which CDR writes exactly as the
//! sequence (a `uint32` length, then the bytes) but in one copy instead of one call per
//! byte — a 640×480 depth cloud is 4.9 MB.

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A message type's ROS 2 package and name (`sensor_msgs`, `Joy`).
pub trait RosType: Serialize + for<'de> Deserialize<'de> + Send + 'static {
    /// The package, e.g. `sensor_msgs`.
    const PACKAGE: &'static str;
    /// The type's name, e.g. `Joy`.
    const NAME: &'static str;
    /// The DDS type name ROS 2 registers: `sensor_msgs::msg::dds_::Joy_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_type {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosType for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $t {}
    };
}

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// A time from seconds (clamped at 0; ROS time is never negative here).
    pub fn from_secs_f64(t: f64) -> Self {
        let t = if t.is_finite() { t.max(0.0) } else { 0.0 };
        let sec = t.floor();
        let mut nanosec = ((t - sec) * 1e9).round() as u32;
        let mut sec = sec as i32;
        if nanosec >= 1_000_000_000 {
            nanosec -= 1_000_000_000;
            sec += 1;
        }
        Self { sec, nanosec }
    }

    /// Seconds.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Header {
    pub fn new(stamp: Time, frame_id: &str) -> Self {
        Self {
            stamp,
            frame_id: frame_id.to_string(),
        }
    }
}

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}
ros_type!(Twist, "geometry_msgs", "Twist");

impl Twist {
    /// A planar twist: v forward (x), ω about z.
    pub fn planar(v: f64, omega: f64) -> Self {
        Self {
            linear: Vector3 {
                x: v,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: omega,
            },
        }
    }
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::from_yaw(0.0)
    }
}

impl Quaternion {
    /// A rotation by `yaw` about z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation's yaw (about z).
    pub fn yaw(&self) -> f64 {
        (2.0 * (self.w * self.z + self.x * self.y))
            .atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
    }
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}
ros_type!(PoseStamped, "geometry_msgs", "PoseStamped");

/// `float64[36]`: a 6×6 covariance, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut c = [0.0; 36];
                for (i, slot) in c.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// geometry_msgs/PoseWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// geometry_msgs/TwistWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// nav_msgs/Odometry.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}
ros_type!(Odometry, "nav_msgs", "Odometry");

/// sensor_msgs/Joy.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Joy {
    pub header: Header,
    pub axes: Vec<f32>,
    pub buttons: Vec<i32>,
}
ros_type!(Joy, "sensor_msgs", "Joy");

/// sensor_msgs/LaserScan.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}
ros_type!(LaserScan, "sensor_msgs", "LaserScan");

/// sensor_msgs/PointField.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

impl PointField {
    /// `PointField.FLOAT32`.
    pub const FLOAT32: u8 = 7;
    /// `PointField.FLOAT64`.
    pub const FLOAT64: u8 = 8;
}

/// sensor_msgs/PointCloud2.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointCloud2 {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    #[serde(with = "octets")]
    pub data: Vec<u8>,
    pub is_dense: bool,
}

/// `uint8[]` as serde bytes: CDR writes and reads it as the `sequence<octet>` it is (length,
/// then the bytes), in one copy. Formats without a byte type (JSON) get a sequence.
pub mod octets {
    use serde::de::{self, SeqAccess, Visitor};
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(v)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec<u8>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a byte sequence")
            }
            fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Vec<u8>, E> {
                Ok(v.to_vec())
            }
            fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Vec<u8>, E> {
                Ok(v)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20));
                while let Some(b) = seq.next_element()? {
                    out.push(b);
                }
                Ok(out)
            }
        }
        d.deserialize_byte_buf(V)
    }
}
ros_type!(PointCloud2, "sensor_msgs", "PointCloud2");

/// sensor_msgs/Range (Jazzy: without the `variance` field later distributions add).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Range {
    pub header: Header,
    pub radiation_type: u8,
    pub field_of_view: f32,
    pub min_range: f32,
    pub max_range: f32,
    pub range: f32,
}
ros_type!(Range, "sensor_msgs", "Range");

impl Range {
    /// `Range.INFRARED`.
    pub const INFRARED: u8 = 1;
}

/// rosgraph_msgs/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}
ros_type!(Clock, "rosgraph_msgs", "Clock");

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// geometry_msgs/TransformStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// tf2_msgs/TFMessage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}
ros_type!(TfMessage, "tf2_msgs", "TFMessage");

/// std_msgs/String (the bridge's diagnostics, one JSON object per message).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}
ros_type!(StringMsg, "std_msgs", "String");

#[cfg(all(test, feature = "ros2"))]
mod tests {
    //! The wire format, byte by byte where it matters (CDR little-endian, as ROS 2 sends it).
    use super::*;
    use byteorder::LittleEndian;
    use ros2_client::dds::rustdds::cdr_encoding;

    fn cdr<T: Serialize>(m: &T) -> Vec<u8> {
        cdr_encoding::to_vec::<T, LittleEndian>(m).unwrap()
    }

    fn back<T: for<'de> Deserialize<'de>>(b: &[u8]) -> T {
        cdr_encoding::from_bytes::<T, LittleEndian>(b).unwrap().0
    }

    #[test]
    fn type_names_are_ros2s() {
        assert_eq!(Joy::dds_type_name(), "sensor_msgs::msg::dds_::Joy_");
        assert_eq!(
            TfMessage::dds_type_name(),
            "tf2_msgs::msg::dds_::TFMessage_"
        );
        assert_eq!(StringMsg::dds_type_name(), "std_msgs::msg::dds_::String_");
    }

    #[test]
    fn joy_is_header_then_two_sequences() {
        let j = Joy {
            header: Header::new(Time { sec: 1, nanosec: 2 }, "j"),
            axes: vec![0.5],
            buttons: vec![1],
        };
        let b = cdr(&j);
        #[rustfmt::skip]
        let want: Vec<u8> = vec![
            1, 0, 0, 0, 2, 0, 0, 0,         // stamp
            2, 0, 0, 0, b'j', 0, 0, 0,      // "j" with its NUL, padded to 4
            1, 0, 0, 0, 0, 0, 0, 0x3f,      // axes: [0.5]
            1, 0, 0, 0, 1, 0, 0, 0,         // buttons: [1]
        ];
        assert_eq!(b, want);
        assert_eq!(back::<Joy>(&b), j);
    }

    #[test]
    fn twist_is_six_doubles() {
        let t = Twist::planar(1.0, -2.0);
        let b = cdr(&t);
        assert_eq!(b.len(), 48);
        assert_eq!(&b[0..8], &1.0f64.to_le_bytes());
        assert_eq!(&b[40..48], &(-2.0f64).to_le_bytes());
        assert_eq!(back::<Twist>(&b), t);
    }

    #[test]
    fn odometry_has_two_fixed_36_covariances_aligned_to_8() {
        let mut o = Odometry {
            header: Header::new(Time { sec: 3, nanosec: 4 }, "odom"),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        o.pose.covariance.0[35] = 7.0;
        o.twist.twist = Twist::planar(0.4, 0.3);
        let b = cdr(&o);
        // Header 17 bytes → 20; child frame 4 + 10 → 34, aligned to 40 for the doubles; pose
        // 56 and its covariance 288 → 384; twist 48 and its covariance 288 → 720.
        assert_eq!(b.len(), 720);
        assert_eq!(&b[376..384], &7.0f64.to_le_bytes());
        assert_eq!(back::<Odometry>(&b), o);
    }

    #[test]
    fn pose_stamped_is_header_then_seven_doubles_aligned_to_8() {
        let p = PoseStamped {
            header: Header::new(Time { sec: 5, nanosec: 6 }, "odom"),
            pose: Pose {
                position: Point {
                    x: 1.5,
                    y: -4.0,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(0.7),
            },
        };
        let b = cdr(&p);
        // Header: stamp 8, "odom" 4 + 5 → 17, padded to 24 for the doubles; 7 doubles → 80.
        assert_eq!(b.len(), 80);
        assert_eq!(&b[12..17], b"odom\0");
        assert_eq!(&b[17..24], &[0; 7]);
        assert_eq!(&b[24..32], &1.5f64.to_le_bytes());
        assert_eq!(&b[32..40], &(-4.0f64).to_le_bytes());
        assert_eq!(&b[72..80], &(0.35f64.cos()).to_le_bytes());
        let back = back::<PoseStamped>(&b);
        assert_eq!(back, p);
        assert!((back.pose.orientation.yaw() - 0.7).abs() < 1e-12);
        assert_eq!(
            PoseStamped::dds_type_name(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
    }

    #[test]
    fn point_cloud_data_is_written_as_the_octet_sequence_it_is() {
        // The same layout with `data` as a plain Vec<u8> (serde's per-element sequence).
        #[derive(Serialize)]
        struct Plain {
            header: Header,
            height: u32,
            width: u32,
            fields: Vec<PointField>,
            is_bigendian: bool,
            point_step: u32,
            row_step: u32,
            data: Vec<u8>,
            is_dense: bool,
        }
        let c = PointCloud2 {
            header: Header::new(Time { sec: 1, nanosec: 0 }, "base_link"),
            height: 2,
            width: 1,
            fields: vec![PointField {
                name: "x".into(),
                offset: 0,
                datatype: PointField::FLOAT32,
                count: 1,
            }],
            is_bigendian: false,
            point_step: 4,
            row_step: 4,
            data: vec![1, 2, 3, 4, 5, 6, 7],
            is_dense: true,
        };
        let plain = Plain {
            header: c.header.clone(),
            height: c.height,
            width: c.width,
            fields: c.fields.clone(),
            is_bigendian: c.is_bigendian,
            point_step: c.point_step,
            row_step: c.row_step,
            data: c.data.clone(),
            is_dense: c.is_dense,
        };
        let b = cdr(&c);
        assert_eq!(b, cdr(&plain));
        assert_eq!(back::<PointCloud2>(&b), c);
        // And through JSON (a format without bytes): a sequence either way.
        let j = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<PointCloud2>(&j).unwrap(), c);
    }

    #[test]
    fn quaternion_yaw_round_trips() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
            assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
        }
        assert_eq!(
            Time::from_secs_f64(1.5),
            Time {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        assert_eq!(Time::from_secs_f64(-1.0), Time::default());
    }
}

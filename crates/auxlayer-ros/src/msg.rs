//! The messages as Rust values, with their CDR encoding and decoding.

use crate::cdr::{CdrError, CdrReader, CdrWriter};
use crate::types::{self, MessageType};

/// A message with a ROS 2 type.
pub trait Message: Sized {
    /// Its type.
    const TYPE: MessageType;
    /// Writes its fields.
    fn write(&self, w: &mut CdrWriter);
    /// Reads its fields.
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;

    /// The message as CDR (header included).
    fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.write(&mut w);
        w.finish()
    }

    /// A message from CDR, which must hold exactly one.
    fn decode(buf: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(buf)?;
        let m = Self::read(&mut r)?;
        r.finish()?;
        Ok(m)
    }
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Message for Vector3 {
    const TYPE: MessageType = types::VECTOR3;
    fn write(&self, w: &mut CdrWriter) {
        w.f64(self.x).f64(self.y).f64(self.z);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Vector3 {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
        })
    }
}

/// `geometry_msgs/msg/Twist`: a unicycle's command is `linear.x = v`, `angular.z = w`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

impl Twist {
    /// The command of a unicycle: forward speed `v` and turn rate `w`.
    pub fn unicycle(v: f64, w: f64) -> Self {
        Twist {
            linear: Vector3 {
                x: v,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: w,
                ..Vector3::default()
            },
        }
    }
}

impl Message for Twist {
    const TYPE: MessageType = types::TWIST;
    fn write(&self, w: &mut CdrWriter) {
        self.linear.write(w);
        self.angular.write(w);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Twist {
            linear: Vector3::read(r)?,
            angular: Vector3::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/Pose2D`: a robot's position and heading.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pose2D {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
}

impl Message for Pose2D {
    const TYPE: MessageType = types::POSE2D;
    fn write(&self, w: &mut CdrWriter) {
        w.f64(self.x).f64(self.y).f64(self.theta);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Pose2D {
            x: r.f64()?,
            y: r.f64()?,
            theta: r.f64()?,
        })
    }
}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MultiArrayDimension {
    /// Its name.
    pub label: String,
    /// Its length.
    pub size: u32,
    /// Its stride.
    pub stride: u32,
}

impl Message for MultiArrayDimension {
    const TYPE: MessageType = types::MULTI_ARRAY_DIMENSION;
    fn write(&self, w: &mut CdrWriter) {
        w.string(&self.label).u32(self.size).u32(self.stride);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(MultiArrayDimension {
            label: r.string()?,
            size: r.u32()?,
            stride: r.u32()?,
        })
    }
}

/// `std_msgs/msg/Float64MultiArray` (`layout.dim`, `layout.data_offset`, `data`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Float64MultiArray {
    /// `layout.dim`: empty for a plain vector.
    pub dim: Vec<MultiArrayDimension>,
    /// `layout.data_offset`.
    pub data_offset: u32,
    /// The numbers.
    pub data: Vec<f64>,
}

impl Float64MultiArray {
    /// A plain vector: no dimensions, no offset.
    pub fn vector(data: Vec<f64>) -> Self {
        Float64MultiArray {
            data,
            ..Self::default()
        }
    }
}

impl Message for Float64MultiArray {
    const TYPE: MessageType = types::FLOAT64_MULTI_ARRAY;
    fn write(&self, w: &mut CdrWriter) {
        w.len(self.dim.len());
        for d in &self.dim {
            d.write(w);
        }
        w.u32(self.data_offset).f64_seq(&self.data);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        // A dimension takes at least 12 bytes (an empty label, size, stride).
        let n = r.len(12)?;
        let dim = (0..n)
            .map(|_| MultiArrayDimension::read(r))
            .collect::<Result<_, _>>()?;
        Ok(Float64MultiArray {
            dim,
            data_offset: r.u32()?,
            data: r.f64_seq()?,
        })
    }
}

/// `auxlayer_msgs/msg/Event`: a transmission of a layer, or of one of its agents.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Run time of the transmission, seconds (the exact number of the run).
    pub t: f64,
    /// `physical` or `auxiliary`.
    pub layer: String,
    /// The agent, 1-based; 0 for a sample of the whole layer.
    pub agent: u32,
    /// The sender's sequence number (its first transmission after the initial sample
    /// is 1).
    pub sequence: u64,
}

impl Message for Event {
    const TYPE: MessageType = types::EVENT;
    fn write(&self, w: &mut CdrWriter) {
        w.f64(self.t)
            .string(&self.layer)
            .u32(self.agent)
            .u64(self.sequence);
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Event {
            t: r.f64()?,
            layer: r.string()?,
            agent: r.u32()?,
            sequence: r.u64()?,
        })
    }
}

/// `nav_msgs/msg/Odometry`, as robots report their pose: the header, the child frame,
/// the pose (position and orientation quaternion) and the twist, each with its 6 x 6
/// covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// `header.stamp`: seconds and nanoseconds.
    pub stamp: (i32, u32),
    /// `header.frame_id`.
    pub frame_id: String,
    /// `child_frame_id`.
    pub child_frame_id: String,
    /// `pose.pose.position`.
    pub position: Vector3,
    /// `pose.pose.orientation` as `(x, y, z, w)`.
    pub orientation: [f64; 4],
    /// `pose.covariance`.
    pub pose_covariance: [f64; 36],
    /// `twist.twist`.
    pub twist: Twist,
    /// `twist.covariance`.
    pub twist_covariance: [f64; 36],
}

impl Default for Odometry {
    fn default() -> Self {
        Odometry {
            stamp: (0, 0),
            frame_id: String::new(),
            child_frame_id: String::new(),
            position: Vector3::default(),
            orientation: [0.0, 0.0, 0.0, 1.0],
            pose_covariance: [0.0; 36],
            twist: Twist::default(),
            twist_covariance: [0.0; 36],
        }
    }
}

impl Odometry {
    /// The heading (yaw, rad, in `(-pi, pi]`) of the orientation quaternion: the
    /// rotation about `z`.
    pub fn yaw(&self) -> f64 {
        let [x, y, z, w] = self.orientation;
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }

    /// A planar pose: position `(x, y)` and heading `theta` (a rotation about `z`).
    pub fn planar(x: f64, y: f64, theta: f64) -> Self {
        Odometry {
            position: Vector3 { x, y, z: 0.0 },
            orientation: [0.0, 0.0, (0.5 * theta).sin(), (0.5 * theta).cos()],
            ..Odometry::default()
        }
    }
}

fn f64_array(r: &mut CdrReader<'_>) -> Result<[f64; 36], CdrError> {
    let mut a = [0.0; 36];
    for v in &mut a {
        *v = r.f64()?;
    }
    Ok(a)
}

impl Message for Odometry {
    const TYPE: MessageType = types::ODOMETRY;
    fn write(&self, w: &mut CdrWriter) {
        w.i32(self.stamp.0)
            .u32(self.stamp.1)
            .string(&self.frame_id)
            .string(&self.child_frame_id);
        self.position.write(w);
        for &q in &self.orientation {
            w.f64(q);
        }
        for &c in &self.pose_covariance {
            w.f64(c);
        }
        self.twist.write(w);
        for &c in &self.twist_covariance {
            w.f64(c);
        }
    }
    fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Odometry {
            stamp: (r.i32()?, r.u32()?),
            frame_id: r.string()?,
            child_frame_id: r.string()?,
            position: Vector3::read(r)?,
            orientation: [r.f64()?, r.f64()?, r.f64()?, r.f64()?],
            pose_covariance: f64_array(r)?,
            twist: Twist::read(r)?,
            twist_covariance: f64_array(r)?,
        })
    }
}

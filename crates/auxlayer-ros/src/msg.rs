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

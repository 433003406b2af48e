//! ROS 2 messages for auxlayer, without a ROS install: a CDR writer and reader
//! ([`cdr`]), the message types as ROS 2 describes them with their `ros2msg` schemas
//! and RIHS01 type hashes ([`types`]), the messages as Rust values ([`msg`]), and MCAP
//! recordings of a run ([`record`]) and the same channels for a live server ([`live`]) that Foxglove, Lichtblick, PlotJuggler and Rerun
//! open, and rmw_zenoh's wire format ([`rmw`]) to speak ROS 2 over zenoh.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cdr;
pub mod live;
pub mod msg;
pub mod record;
pub mod rmw;
pub mod types;

pub use cdr::{CdrError, CdrReader, CdrWriter};
pub use msg::{
    Event, Float64MultiArray, Message, MultiArrayDimension, Odometry, Pose2D, Twist, Vector3,
};
pub use record::{number_events, write_run, LogClock, McapWriter, RecordError, RunMessages};
pub use types::MessageType;

//! Message types as ROS 2 describes them: the fields of each type, the `ros2msg`
//! schema text (self-contained: the types it uses follow in `MSG:` sections) and the
//! RIHS01 type hash of REP-2016 (the SHA-256 of the type description's JSON).

use sha2::{Digest, Sha256};
use std::fmt::Write as _;

/// The type of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    /// `float64`.
    Float64,
    /// `int32`.
    Int32,
    /// `uint32`.
    Uint32,
    /// `uint64`.
    Uint64,
    /// `string` (unbounded).
    String,
    /// Another message type, by its full name (`pkg/msg/Type`).
    Nested(&'static str),
}

impl FieldType {
    /// The `FieldType.msg` id of `type_description_interfaces` (REP-2016).
    fn id(self) -> u8 {
        match self {
            FieldType::Nested(_) => 1,
            FieldType::Int32 => 6,
            FieldType::Uint32 => 7,
            FieldType::Uint64 => 9,
            FieldType::Float64 => 11,
            FieldType::String => 17,
        }
    }

    /// The name in `.msg` text: a primitive, or `pkg/Type` for a message.
    fn msg_name(self) -> String {
        match self {
            FieldType::Float64 => "float64".into(),
            FieldType::Int32 => "int32".into(),
            FieldType::Uint32 => "uint32".into(),
            FieldType::Uint64 => "uint64".into(),
            FieldType::String => "string".into(),
            FieldType::Nested(full) => short_name(full),
        }
    }
}

/// `pkg/msg/Type` as `pkg/Type`.
fn short_name(full: &str) -> String {
    full.replacen("/msg/", "/", 1)
}

/// One field of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Its name.
    pub name: &'static str,
    /// Its element type.
    pub ty: FieldType,
    /// Whether it is an unbounded sequence (`T[]`) of that type.
    pub sequence: bool,
    /// The length of a fixed-size array (`T[N]`), 0 for a single value.
    pub fixed: usize,
}

const fn field(name: &'static str, ty: FieldType) -> Field {
    Field {
        name,
        ty,
        sequence: false,
        fixed: 0,
    }
}

const fn seq(name: &'static str, ty: FieldType) -> Field {
    Field {
        name,
        ty,
        sequence: true,
        fixed: 0,
    }
}

const fn fixed(name: &'static str, ty: FieldType, n: usize) -> Field {
    Field {
        name,
        ty,
        sequence: false,
        fixed: n,
    }
}

/// A message type: its full name and its fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageType {
    /// `pkg/msg/Type`.
    pub name: &'static str,
    /// The fields, in order.
    pub fields: &'static [Field],
}

/// `geometry_msgs/msg/Vector3`.
pub const VECTOR3: MessageType = MessageType {
    name: "geometry_msgs/msg/Vector3",
    fields: &[
        field("x", FieldType::Float64),
        field("y", FieldType::Float64),
        field("z", FieldType::Float64),
    ],
};

/// `geometry_msgs/msg/Twist`.
pub const TWIST: MessageType = MessageType {
    name: "geometry_msgs/msg/Twist",
    fields: &[
        field("linear", FieldType::Nested(VECTOR3.name)),
        field("angular", FieldType::Nested(VECTOR3.name)),
    ],
};

/// `geometry_msgs/msg/Pose2D`.
pub const POSE2D: MessageType = MessageType {
    name: "geometry_msgs/msg/Pose2D",
    fields: &[
        field("x", FieldType::Float64),
        field("y", FieldType::Float64),
        field("theta", FieldType::Float64),
    ],
};

/// `std_msgs/msg/MultiArrayDimension`.
pub const MULTI_ARRAY_DIMENSION: MessageType = MessageType {
    name: "std_msgs/msg/MultiArrayDimension",
    fields: &[
        field("label", FieldType::String),
        field("size", FieldType::Uint32),
        field("stride", FieldType::Uint32),
    ],
};

/// `std_msgs/msg/MultiArrayLayout`.
pub const MULTI_ARRAY_LAYOUT: MessageType = MessageType {
    name: "std_msgs/msg/MultiArrayLayout",
    fields: &[
        seq("dim", FieldType::Nested(MULTI_ARRAY_DIMENSION.name)),
        field("data_offset", FieldType::Uint32),
    ],
};

/// `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY: MessageType = MessageType {
    name: "std_msgs/msg/Float64MultiArray",
    fields: &[
        field("layout", FieldType::Nested(MULTI_ARRAY_LAYOUT.name)),
        seq("data", FieldType::Float64),
    ],
};

/// `auxlayer_msgs/msg/Event`: one transmission of a layer (or of one agent of it).
pub const EVENT: MessageType = MessageType {
    name: "auxlayer_msgs/msg/Event",
    fields: &[
        field("t", FieldType::Float64),
        field("layer", FieldType::String),
        field("agent", FieldType::Uint32),
        field("sequence", FieldType::Uint64),
    ],
};

/// `builtin_interfaces/msg/Time`.
pub const TIME: MessageType = MessageType {
    name: "builtin_interfaces/msg/Time",
    fields: &[
        field("sec", FieldType::Int32),
        field("nanosec", FieldType::Uint32),
    ],
};

/// `std_msgs/msg/Header`.
pub const HEADER: MessageType = MessageType {
    name: "std_msgs/msg/Header",
    fields: &[
        field("stamp", FieldType::Nested(TIME.name)),
        field("frame_id", FieldType::String),
    ],
};

/// `geometry_msgs/msg/Point`.
pub const POINT: MessageType = MessageType {
    name: "geometry_msgs/msg/Point",
    fields: VECTOR3.fields,
};

/// `geometry_msgs/msg/Quaternion`.
pub const QUATERNION: MessageType = MessageType {
    name: "geometry_msgs/msg/Quaternion",
    fields: &[
        field("x", FieldType::Float64),
        field("y", FieldType::Float64),
        field("z", FieldType::Float64),
        field("w", FieldType::Float64),
    ],
};

/// `geometry_msgs/msg/Pose`.
pub const POSE: MessageType = MessageType {
    name: "geometry_msgs/msg/Pose",
    fields: &[
        field("position", FieldType::Nested(POINT.name)),
        field("orientation", FieldType::Nested(QUATERNION.name)),
    ],
};

/// `geometry_msgs/msg/PoseWithCovariance`.
pub const POSE_WITH_COVARIANCE: MessageType = MessageType {
    name: "geometry_msgs/msg/PoseWithCovariance",
    fields: &[
        field("pose", FieldType::Nested(POSE.name)),
        fixed("covariance", FieldType::Float64, 36),
    ],
};

/// `geometry_msgs/msg/TwistWithCovariance`.
pub const TWIST_WITH_COVARIANCE: MessageType = MessageType {
    name: "geometry_msgs/msg/TwistWithCovariance",
    fields: &[
        field("twist", FieldType::Nested(TWIST.name)),
        fixed("covariance", FieldType::Float64, 36),
    ],
};

/// `nav_msgs/msg/Odometry`: what many robots report their pose as.
pub const ODOMETRY: MessageType = MessageType {
    name: "nav_msgs/msg/Odometry",
    fields: &[
        field("header", FieldType::Nested(HEADER.name)),
        field("child_frame_id", FieldType::String),
        field("pose", FieldType::Nested(POSE_WITH_COVARIANCE.name)),
        field("twist", FieldType::Nested(TWIST_WITH_COVARIANCE.name)),
    ],
};

/// Every type known here.
pub const ALL: &[MessageType] = &[
    VECTOR3,
    TWIST,
    POSE2D,
    MULTI_ARRAY_DIMENSION,
    MULTI_ARRAY_LAYOUT,
    FLOAT64_MULTI_ARRAY,
    EVENT,
    TIME,
    HEADER,
    POINT,
    QUATERNION,
    POSE,
    POSE_WITH_COVARIANCE,
    TWIST_WITH_COVARIANCE,
    ODOMETRY,
];

/// The type of that name.
pub fn lookup(name: &str) -> Option<MessageType> {
    ALL.iter().copied().find(|t| t.name == name)
}

impl MessageType {
    /// The types it uses, directly or through others, sorted by name, each once.
    pub fn referenced(&self) -> Vec<MessageType> {
        let mut out: Vec<MessageType> = Vec::new();
        let mut todo = vec![*self];
        while let Some(t) = todo.pop() {
            for f in t.fields {
                if let FieldType::Nested(name) = f.ty {
                    let n = lookup(name).expect("every nested type is known");
                    if !out.contains(&n) {
                        out.push(n);
                        todo.push(n);
                    }
                }
            }
        }
        out.sort_by_key(|t| t.name);
        out
    }

    /// The fields as `.msg` lines.
    fn msg_lines(&self) -> String {
        let mut s = String::new();
        for f in self.fields {
            let brackets = if f.sequence {
                "[]".to_string()
            } else if f.fixed > 0 {
                format!("[{}]", f.fixed)
            } else {
                String::new()
            };
            let _ = writeln!(s, "{}{brackets} {}", f.ty.msg_name(), f.name);
        }
        s
    }

    /// The `ros2msg` schema: this type's fields, then each type it uses after a line of
    /// 80 `=` and `MSG: pkg/Type`, as `ros2 bag record` writes it.
    pub fn ros2msg(&self) -> String {
        let mut s = self.msg_lines();
        for r in self.referenced() {
            s.push_str(&"=".repeat(80));
            let _ = writeln!(s, "\nMSG: {}", short_name(r.name));
            s.push_str(&r.msg_lines());
        }
        s
    }

    /// One type description as REP-2016's JSON (without default values).
    fn description_json(&self) -> String {
        let fields: Vec<String> = self
            .fields
            .iter()
            .map(|f| {
                // REP-2016: a fixed array's id is its element's plus 48, with its
                // length as the capacity; an unbounded sequence's plus 144.
                let id = u16::from(f.ty.id())
                    + if f.sequence {
                        144
                    } else if f.fixed > 0 {
                        48
                    } else {
                        0
                    };
                let capacity = f.fixed;
                let nested = match f.ty {
                    FieldType::Nested(n) => n,
                    _ => "",
                };
                format!(
                    "{{\"name\": \"{}\", \"type\": {{\"type_id\": {id}, \"capacity\": {capacity}, \"string_capacity\": 0, \"nested_type_name\": \"{nested}\"}}}}",
                    f.name
                )
            })
            .collect();
        format!(
            "{{\"type_name\": \"{}\", \"fields\": [{}]}}",
            self.name,
            fields.join(", ")
        )
    }

    /// The text the RIHS01 hash is taken of: the type description and the referenced
    /// ones, as Python's `json.dumps` with separators `, ` and `: ` writes them.
    pub fn hashable_json(&self) -> String {
        let refs: Vec<String> = self
            .referenced()
            .iter()
            .map(MessageType::description_json)
            .collect();
        format!(
            "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
            self.description_json(),
            refs.join(", ")
        )
    }

    /// The RIHS01 type hash, as ROS 2 writes it: `RIHS01_` and 64 hexadecimal digits.
    pub fn type_hash(&self) -> String {
        let digest = Sha256::digest(self.hashable_json().as_bytes());
        let mut s = String::from("RIHS01_");
        for b in digest {
            let _ = write!(s, "{b:02x}");
        }
        s
    }
}

//! The encoders against ROS 2's published type hashes and CDR layouts.

use auxlayer_ros::cdr::{CdrError, CdrReader, HEADER};
use auxlayer_ros::types::{self, MessageType};
use auxlayer_ros::{Event, Float64MultiArray, Message, MultiArrayDimension, Pose2D, Twist};

fn hash(t: MessageType) -> String {
    t.type_hash()
}

#[test]
fn type_hashes_are_those_ros_2_publishes() {
    assert_eq!(
        hash(types::TWIST),
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    );
    assert_eq!(
        hash(types::FLOAT64_MULTI_ARRAY),
        "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f"
    );
    assert_eq!(
        hash(types::POSE2D),
        "RIHS01_d68efa5b46e70f7b16ca23085474fdac5a44b638783ec42f661da64da4724ccc"
    );
}

/// The event type's description and hash, pinned: a change to its fields changes both,
/// and every recording made before would then name a different type.
#[test]
fn the_event_type_is_pinned() {
    assert_eq!(
        types::EVENT.ros2msg(),
        "float64 t\nstring layer\nuint32 agent\nuint64 sequence\n"
    );
    assert_eq!(
        types::EVENT.hashable_json(),
        concat!(
            r#"{"type_description": {"type_name": "auxlayer_msgs/msg/Event", "fields": ["#,
            r#"{"name": "t", "type": {"type_id": 11, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}, "#,
            r#"{"name": "layer", "type": {"type_id": 17, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}, "#,
            r#"{"name": "agent", "type": {"type_id": 7, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}, "#,
            r#"{"name": "sequence", "type": {"type_id": 9, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}]}, "#,
            r#""referenced_type_descriptions": []}"#
        )
    );
    assert_eq!(hash(types::EVENT), EVENT_HASH);
}

const EVENT_HASH: &str = "RIHS01_bdf20d2833ce522dd0866688c616a9547ec083796ad9e5577f017bf19f958dad";

#[test]
fn schemas_are_self_contained() {
    let s = types::FLOAT64_MULTI_ARRAY.ros2msg();
    let sep = "=".repeat(80);
    assert_eq!(
        s,
        format!(
            "std_msgs/MultiArrayLayout layout\nfloat64[] data\n{sep}\nMSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n{sep}\nMSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n"
        )
    );
    let s = types::TWIST.ros2msg();
    assert_eq!(
        s,
        format!("geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n{sep}\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")
    );
    assert_eq!(
        types::POSE2D.ros2msg(),
        "float64 x\nfloat64 y\nfloat64 theta\n"
    );
}

#[test]
fn sizes_are_those_of_ros_2() {
    assert_eq!(Twist::unicycle(0.1, -0.2).encode().len(), 52);
    assert_eq!(Pose2D::default().encode().len(), 28);
    assert_eq!(Float64MultiArray::vector(vec![]).encode().len(), 16);
    for n in 1..6 {
        let m = Float64MultiArray::vector(vec![1.5; n]);
        assert_eq!(m.encode().len(), 20 + 8 * n, "{n} values");
    }
}

#[test]
fn byte_layouts() {
    let b = Pose2D {
        x: 1.0,
        y: -2.0,
        theta: 0.5,
    }
    .encode();
    let mut want = HEADER.to_vec();
    for v in [1.0f64, -2.0, 0.5] {
        want.extend_from_slice(&v.to_le_bytes());
    }
    assert_eq!(b, want);

    // Float64MultiArray [3.25, -1]: dim count 0, data_offset 0, count 2, 4 bytes of
    // padding (the data is aligned to 8 from the end of the header), the numbers.
    let b = Float64MultiArray::vector(vec![3.25, -1.0]).encode();
    let mut want = HEADER.to_vec();
    want.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0]);
    want.extend_from_slice(&3.25f64.to_le_bytes());
    want.extend_from_slice(&(-1.0f64).to_le_bytes());
    assert_eq!(b, want);

    // Event: t, the string's length with its NUL, "physical\0" (9 bytes, then 3 of
    // padding to the agent's 4), agent, 4 bytes of padding, sequence.
    let b = Event {
        t: 0.125,
        layer: "physical".into(),
        agent: 3,
        sequence: 7,
    }
    .encode();
    let mut want = HEADER.to_vec();
    want.extend_from_slice(&0.125f64.to_le_bytes());
    want.extend_from_slice(&9u32.to_le_bytes());
    want.extend_from_slice(b"physical\0\0\0\0");
    want.extend_from_slice(&3u32.to_le_bytes());
    want.extend_from_slice(&[0; 4]);
    want.extend_from_slice(&7u64.to_le_bytes());
    assert_eq!(b, want);
}

#[test]
fn round_trips() {
    let tw = Twist::unicycle(0.25, -1.0e-3);
    assert_eq!(Twist::decode(&tw.encode()).unwrap(), tw);
    let p = Pose2D {
        x: f64::MIN_POSITIVE,
        y: -0.0,
        theta: std::f64::consts::TAU - 1e-16,
    };
    let back = Pose2D::decode(&p.encode()).unwrap();
    assert_eq!(back.x.to_bits(), p.x.to_bits());
    assert_eq!(back.y.to_bits(), p.y.to_bits());
    assert_eq!(back, p);
    let a = Float64MultiArray {
        dim: vec![
            MultiArrayDimension {
                label: "agents".into(),
                size: 3,
                stride: 3,
            },
            MultiArrayDimension {
                label: "".into(),
                size: 1,
                stride: 1,
            },
        ],
        data_offset: 2,
        data: vec![1.0, 2.0, 0.1 + 0.2],
    };
    assert_eq!(Float64MultiArray::decode(&a.encode()).unwrap(), a);
    for layer in ["physical", "auxiliary", ""] {
        let e = Event {
            t: 12.345678901234567,
            layer: layer.into(),
            agent: u32::MAX,
            sequence: u64::MAX - 1,
        };
        assert_eq!(Event::decode(&e.encode()).unwrap(), e);
    }
}

#[test]
fn bad_buffers_are_errors() {
    let b = Pose2D::default().encode();
    assert!(matches!(
        Pose2D::decode(&b[..27]),
        Err(CdrError::Truncated { .. })
    ));
    let mut big_endian = b.clone();
    big_endian[1] = 0;
    assert!(matches!(
        Pose2D::decode(&big_endian),
        Err(CdrError::Header { .. })
    ));
    let mut longer = b.clone();
    longer.push(0);
    assert_eq!(Pose2D::decode(&longer), Err(CdrError::Trailing(1)));
    // A sequence length far beyond the buffer is refused before any allocation.
    let mut huge = Float64MultiArray::vector(vec![1.0]).encode();
    huge[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        Float64MultiArray::decode(&huge),
        Err(CdrError::Truncated { .. })
    ));
    let mut no_nul = Event {
        t: 0.0,
        layer: "ab".into(),
        agent: 0,
        sequence: 0,
    }
    .encode();
    no_nul[18] = b'c';
    assert!(matches!(
        Event::decode(&no_nul),
        Err(CdrError::String { .. })
    ));
    assert!(CdrReader::new(&[0, 1]).is_err());
}

/// A unicycle command (v = 0.25, w = -0.5) as `rosbags` serializes it (pinned the same
/// in `python/tests/test_mcap.py`).
const TWIST_BYTES: &str = "00010000000000000000d03f0000000000000000000000000000000000000000000000000000000000000000000000000000e0bf";

#[test]
fn a_twist_is_what_rosbags_writes() {
    let hex: String = Twist::unicycle(0.25, -0.5)
        .encode()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(hex, TWIST_BYTES);
}

/// `nav_msgs/msg/Odometry` and the types it uses: hashes as `rosbags` computes them
/// (its `hash_rihs01`, REP-2016; fixed arrays are `float64[36]`).
#[test]
fn odometry_hashes_are_those_of_rosbags() {
    for (t, h) in [
        (
            types::ODOMETRY,
            "3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
        ),
        (
            types::HEADER,
            "f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
        ),
        (
            types::TIME,
            "b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        (
            types::POSE_WITH_COVARIANCE,
            "9a7c0fd234b7f45c6098745ecccd773ca1085670e64107135397aee31c02e1bb",
        ),
        (
            types::TWIST_WITH_COVARIANCE,
            "49f574f033f095d8b6cd1beaca5ca7925e296e84af1716d16c89d38b059c8c18",
        ),
        (
            types::POSE,
            "d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa",
        ),
        (
            types::POINT,
            "6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
        ),
        (
            types::QUATERNION,
            "8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
        ),
    ] {
        assert_eq!(hash(t), format!("RIHS01_{h}"), "{}", t.name);
    }
    assert!(types::POSE_WITH_COVARIANCE
        .ros2msg()
        .starts_with("geometry_msgs/Pose pose\nfloat64[36] covariance\n"));
}

/// An odometry message as `rosbags` serializes it: 716 bytes with that SHA-256 (stamp
/// (3, 500), frames `map` and `robot1`, position (1.5, -0.25, 0), heading 2 rad,
/// covariance entries 0 = 0.01 and 35 = 0.02, twist (0.3, -0.6), twist covariance
/// entry 7 = 0.5).
#[test]
fn an_odometry_is_what_rosbags_writes() {
    use sha2::{Digest, Sha256};
    let mut m = auxlayer_ros::Odometry::planar(1.5, -0.25, 2.0);
    m.stamp = (3, 500);
    m.frame_id = "map".into();
    m.child_frame_id = "robot1".into();
    m.pose_covariance[0] = 0.01;
    m.pose_covariance[35] = 0.02;
    m.twist = Twist::unicycle(0.3, -0.6);
    m.twist_covariance[7] = 0.5;
    let b = m.encode();
    assert_eq!(b.len(), 716);
    let hex: String = Sha256::digest(&b)
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect();
    assert_eq!(
        hex,
        "35d39634770ca6adff32c09b9ca4450e02a3c57ca68d3f2c57111639b37c9d09"
    );
    let back = auxlayer_ros::Odometry::decode(&b).unwrap();
    assert_eq!(back, m);
    assert!((back.yaw() - 2.0).abs() < 1e-15);
    assert!((auxlayer_ros::Odometry::planar(0.0, 0.0, -3.0).yaw() + 3.0).abs() < 1e-15);
}

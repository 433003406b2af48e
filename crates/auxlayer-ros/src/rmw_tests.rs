//! The format details pinned, each with where rmw_zenoh (ros2/rmw_zenoh) has it.

use super::*;
use crate::types::{EVENT, FLOAT64_MULTI_ARRAY, POSE2D, TWIST};

const ZID: &str = "1234abcd";

#[test]
fn dds_type_names_are_the_ros_names_under_dds_() {
    // ros2/rmw_zenoh rmw_zenoh_cpp/src/detail/graph_cache.cpp (`_demangle_if_ros_type`):
    // `pkg::msg::dds_::Type_` is shown as `pkg/msg/Type`.
    assert_eq!(
        dds_type_name("geometry_msgs/msg/Twist").unwrap(),
        "geometry_msgs::msg::dds_::Twist_"
    );
    assert_eq!(
        dds_type_name(EVENT.name).unwrap(),
        "auxlayer_msgs::msg::dds_::Event_"
    );
    for t in [TWIST, POSE2D, FLOAT64_MULTI_ARRAY, EVENT] {
        let dds = dds_type_name(t.name).unwrap();
        assert_eq!(ros_type_name(&dds).as_deref(), Some(t.name));
    }
    assert_eq!(ros_type_name("std_msgs::msg::String"), None, "no dds_");
    assert_eq!(ros_type_name("not_a_ros_type"), None);
    for bad in [
        "Twist",
        "geometry_msgs/Twist",
        "geometry_msgs/srv/Twist",
        "/msg/T",
    ] {
        assert!(dds_type_name(bad).is_err(), "{bad}");
    }
}

#[test]
fn data_keys_are_domain_topic_type_and_hash() {
    // ros2/rmw_zenoh rmw_zenoh_cpp/src/detail/liveliness_utils.cpp (`TopicInfo`): the
    // domain, the topic with its leading and trailing `/` stripped, the type, the hash.
    assert_eq!(
        data_key(0, "/robot1/pose", &POSE2D, Distro::Jazzy).unwrap(),
        "0/robot1/pose/geometry_msgs::msg::dds_::Pose2D_/\
         RIHS01_d68efa5b46e70f7b16ca23085474fdac5a44b638783ec42f661da64da4724ccc"
    );
    assert_eq!(
        data_key(7, "/robot2/cmd_vel", &TWIST, Distro::Humble).unwrap(),
        "7/robot2/cmd_vel/geometry_msgs::msg::dds_::Twist_/TypeHashNotSupported"
    );
    assert!(data_key(0, "robot1/pose", &POSE2D, Distro::Jazzy).is_err());
    assert!(data_key(0, "/robot 1/pose", &POSE2D, Distro::Jazzy).is_err());
}

#[test]
fn topics_are_qualified_by_the_namespace() {
    assert_eq!(qualified_topic("", "/robot1/pose").unwrap(), "/robot1/pose");
    assert_eq!(
        qualified_topic("/lab", "robot1/pose").unwrap(),
        "/lab/robot1/pose"
    );
    assert_eq!(qualified_topic("", "robot1/pose").unwrap(), "/robot1/pose");
    let e = qualified_topic("lab", "x").unwrap_err().to_string();
    assert!(
        e.contains("namespace") && e.contains("\"lab\"") && e.contains("start with /"),
        "{e}"
    );
    assert!(qualified_topic("/1lab", "x").is_err());
}

#[test]
fn the_compact_qos_leaves_out_rmw_zenohs_defaults() {
    // ros2/rmw_zenoh rmw_zenoh_cpp/src/detail/liveliness_utils.cpp (`qos_to_keyexpr`):
    // reliability:durability:history,depth:deadline s,ns:lifespan s,ns:liveliness,lease
    // s,ns, each empty when it is the default of rmw_zenoh_cpp/src/detail/qos.cpp
    // (reliable, transient local, keep last 42, infinite durations, automatic).
    assert_eq!(Qos::RMW_ZENOH_DEFAULT.compact(), "::,:,:,:,,");
    assert_eq!(Qos::ROS_DEFAULT.compact(), ":2:,10:,:,:,,");
    let best_effort_keep_all = Qos {
        reliability: 2,
        history: 2,
        deadline: (1, 500),
        ..Qos::ROS_DEFAULT
    };
    assert_eq!(best_effort_keep_all.compact(), "2:2:2,10:1,500:,:,,");
    for q in [
        Qos::RMW_ZENOH_DEFAULT,
        Qos::ROS_DEFAULT,
        best_effort_keep_all,
    ] {
        assert_eq!(Qos::parse(&q.compact()).unwrap(), q);
    }
    // `keyexpr_to_qos`: 6 parts, of 1, 1, 2, 2, 2 and 3 values.
    for bad in [
        "::,:,:,:,",
        "::,:,:,:",
        ":::,:,:,,",
        "x::,:,:,:,,",
        "::,-1:,:,:,,",
    ] {
        assert!(Qos::parse(bad).is_err(), "{bad}");
    }
}

fn node() -> Token {
    Token::node(0, ZID, 0, "", "auxlayer_physical").unwrap()
}

#[test]
fn node_tokens_name_domain_session_ids_enclave_namespace_and_node() {
    // ros2/rmw_zenoh rmw_zenoh_cpp/src/detail/liveliness_utils.cpp (`Entity::Entity`):
    // @ros2_lv/<domain>/<zid>/<nid>/<id>/NN/<enclave>/<namespace>/<node>, `/` written
    // `%` (`mangle_name`), so an empty namespace and the default enclave are `%`; a
    // node's id is its node id (rmw_node_data.cpp).
    assert_eq!(
        node().key(),
        "@ros2_lv/0/1234abcd/0/0/NN/%/%/auxlayer_physical"
    );
    let n = Token::node(3, ZID, 2, "/lab/west", "auxlayer_auxiliary").unwrap();
    assert_eq!(
        n.key(),
        "@ros2_lv/3/1234abcd/2/2/NN/%/%lab%west/auxlayer_auxiliary"
    );
    assert_eq!(Token::parse(&n.key()).unwrap(), n);
    assert!(Token::node(0, ZID, 0, "", "a/b").is_err());
    assert!(Token::node(0, "", 0, "", "a").is_err());
}

#[test]
fn publisher_and_subscription_tokens_append_topic_type_hash_and_qos() {
    // liveliness_utils.cpp (`Entity::Entity`): .../<topic>/<type>/<hash>/<qos>, the
    // topic mangled, MP for a publisher and MS for a subscription.
    let t = TopicInfo::new("/robot1/pose", &POSE2D, Distro::Jazzy, Qos::ROS_DEFAULT).unwrap();
    let p = node().endpoint(5, EntityKind::Publisher, t.clone());
    assert_eq!(
        p.key(),
        "@ros2_lv/0/1234abcd/0/5/MP/%/%/auxlayer_physical/%robot1%pose/\
         geometry_msgs::msg::dds_::Pose2D_/\
         RIHS01_d68efa5b46e70f7b16ca23085474fdac5a44b638783ec42f661da64da4724ccc/:2:,10:,:,:,,"
    );
    let s = node().endpoint(6, EntityKind::Subscription, t);
    assert!(s.key().contains("/6/MS/"), "{}", s.key());
    for tok in [&p, &s] {
        assert_eq!(&Token::parse(&tok.key()).unwrap(), tok);
    }
    assert_eq!(
        p.topic.as_ref().unwrap().ros_type().as_deref(),
        Some("geometry_msgs/msg/Pose2D")
    );
    let humble = TopicInfo::new("/a", &TWIST, Distro::Humble, Qos::ROS_DEFAULT).unwrap();
    assert!(node()
        .endpoint(1, EntityKind::Publisher, humble)
        .key()
        .contains("/geometry_msgs::msg::dds_::Twist_/TypeHashNotSupported/"));
}

#[test]
fn malformed_tokens_are_refused() {
    let good = node().key();
    assert!(Token::parse(&good).is_ok());
    for bad in [
        "@ros2_lv/0/1234abcd/0/0/NN/%/%",
        "@ros2_lx/0/1234abcd/0/0/NN/%/%/n",
        "@ros2_lv/0/1234abcd/0/0/XX/%/%/n",
        "@ros2_lv/0/1234abcd//0/NN/%/%/n",
        "@ros2_lv/x/1234abcd/0/0/NN/%/%/n",
        "@ros2_lv/0/1234abcd/0/0/MP/%/%/n",
        "@ros2_lv/0/1234abcd/0/0/NN/%/%/n/%t/a::msg::dds_::T_/h/::,:,:,:,,",
    ] {
        assert!(Token::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn gids_are_the_xxh3_128_of_the_token_low_half_first() {
    // liveliness_utils.cpp (`Entity::Entity`): the token's XXH3-128
    // (simplified_xxhash3.cpp), `low64` then `high64` copied as they lie in memory
    // (little-endian). The values are those of the Python `xxhash` package's
    // `xxh3_128`: of no bytes 0x99aa06d3014798d86001c324468d497f.
    let hex = |g: [u8; 16]| g.iter().map(|b| format!("{b:02x}")).collect::<String>();
    assert_eq!(hex(gid("")), "7f498d4624c30160d8984701d306aa99");
    assert_eq!(hex(node().gid()), "c113c4f287cb84a40942b0ec39aa375d");
    // A publisher's token (181 bytes) and twice it (362: XXH3's long-input path).
    let t = TopicInfo::new("/robot1/pose", &POSE2D, Distro::Jazzy, Qos::ROS_DEFAULT).unwrap();
    let p = node().endpoint(5, EntityKind::Publisher, t).key();
    assert_eq!(p.len(), 181);
    assert_eq!(hex(gid(&p)), "6bd9ab6a18e200400c4b192d9cfb8618");
    assert_eq!(hex(gid(&p.repeat(2))), "947dc6dc4140cb913d03b90ccc085d30");
}

#[test]
fn attachments_are_sequence_timestamp_and_gid_in_33_bytes() {
    // rmw_zenoh_cpp/src/detail/attachment_helpers.cpp (`serialize_to_zbytes`, releases
    // on zenoh 1.x): the sequence number and the source timestamp as zenoh's
    // serializer writes an int64 (8 bytes, little-endian), then the GID as a buffer
    // (its length, 16, in one byte, then its bytes).
    let gid: [u8; 16] = core::array::from_fn(|i| i as u8 + 0xa0);
    let a = Attachment {
        sequence: 0x0102,
        source_timestamp: 1_700_000_000_123_456_789,
        gid,
    };
    let b = a.encode();
    assert_eq!(b.len(), 33);
    assert_eq!(&b[..8], &[0x02, 0x01, 0, 0, 0, 0, 0, 0]);
    assert_eq!(&b[8..16], &1_700_000_000_123_456_789i64.to_le_bytes());
    assert_eq!(b[16], 16);
    assert_eq!(&b[17..], &gid);
    assert_eq!(Attachment::decode(&b).unwrap(), a);
    assert!(Attachment::decode(&b[..32]).is_err());
    let mut wrong = b;
    wrong[16] = 15;
    assert!(Attachment::decode(&wrong).is_err());
}

#[test]
fn a_publisher_numbers_its_messages_from_one_with_its_own_gid() {
    // rmw_zenoh_cpp/src/detail/rmw_publisher_data.cpp: `sequence_number_(1)`, one more
    // per message; the GID is the publisher's token's.
    let mut p = PublisherState::new(
        &node(),
        1,
        "/auxlayer/events",
        &EVENT,
        Distro::Jazzy,
        Qos::ROS_DEFAULT,
    )
    .unwrap();
    assert!(p
        .data_key
        .starts_with("0/auxlayer/events/auxlayer_msgs::msg::dds_::Event_/RIHS01_"));
    let a1 = p.next_attachment(10);
    let a2 = p.next_attachment(20);
    assert_eq!((a1.sequence, a2.sequence), (1, 2));
    assert_eq!(a1.gid, p.token.gid());
    assert_eq!(a1.gid, a2.gid);
    assert_eq!(a2.source_timestamp, 20);
}

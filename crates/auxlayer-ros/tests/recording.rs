//! An MCAP recording of the paper's robot scenario, read back with the `mcap` crate and
//! this crate's CDR reader: every row, event and pose, with its log time.

use auxlayer::robot::Unicycle;
use auxlayer::{simulate, Scenario};
use auxlayer_ros::msg::{Event, Float64MultiArray, Message, Pose2D};
use auxlayer_ros::record::{number_events, write_run, LogClock, RunMessages};
use auxlayer_ros::types;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn robots() -> Scenario {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-robots-attack.toml");
    // A shorter horizon keeps the test quick; the rows are still the run's.
    Scenario::from_path(&p, &["t_end=8.0".to_string()]).expect("the scenario loads")
}

/// Messages per topic: (log time, publish time, sequence, data), and the channels'
/// schema names and encodings.
type Topics = BTreeMap<String, Vec<(u64, u64, u32, Vec<u8>)>>;

fn read(path: &std::path::Path) -> (Topics, BTreeMap<String, (String, String, String)>) {
    let bytes = std::fs::read(path).unwrap();
    let mut topics = Topics::new();
    let mut kinds = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        kinds.insert(
            m.channel.topic.clone(),
            (
                schema.name.clone(),
                schema.encoding.clone(),
                m.channel.message_encoding.clone(),
            ),
        );
        assert_eq!(
            std::str::from_utf8(&schema.data).unwrap(),
            types::lookup(&schema.name).unwrap().ros2msg()
        );
        topics.entry(m.channel.topic.clone()).or_default().push((
            m.log_time,
            m.publish_time,
            m.sequence,
            m.data.to_vec(),
        ));
    }
    (topics, kinds)
}

#[test]
fn a_recording_holds_every_row_event_and_pose() {
    let sc = robots();
    let run = simulate(&sc);
    assert!(run.termination.completed());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/robots.mcap");
    let events = number_events(&run);
    write_run(
        &path,
        &sc,
        &run,
        RunMessages {
            events: &events,
            clock: LogClock::Epoch,
        },
    )
    .unwrap();
    let summary = mcap::Summary::read(&std::fs::read(&path).unwrap())
        .unwrap()
        .unwrap();
    assert_eq!(summary.stats.unwrap().channel_count, 10);
    let header_profile = {
        let bytes = std::fs::read(&path).unwrap();
        let mut it = mcap::read::LinearReader::new(&bytes).unwrap();
        match it.next().unwrap().unwrap() {
            mcap::records::Record::Header(h) => h.profile,
            other => panic!("the first record is {other:?}"),
        }
    };
    assert_eq!(header_profile, "ros2");
    let (topics, kinds) = read(&path);
    for (topic, (schema, enc, msg_enc)) in &kinds {
        assert_eq!(enc, "ros2msg", "{topic}");
        assert_eq!(msg_enc, "cdr", "{topic}");
        let want = if topic.starts_with("/robot") {
            "geometry_msgs/msg/Pose2D"
        } else if topic == "/auxlayer/events" {
            "auxlayer_msgs/msg/Event"
        } else {
            "std_msgs/msg/Float64MultiArray"
        };
        assert_eq!(schema, want, "{topic}");
    }
    let tr = &run.trajectory;
    let rows = tr.t.len();
    let n = sc.agents();
    let arrays = [
        ("/auxlayer/physical/state", 0..n),
        ("/auxlayer/auxiliary/state", n..2 * n),
        ("/auxlayer/physical/internal", 2 * n..2 * n + 1),
        ("/auxlayer/auxiliary/internal", 2 * n + 1..2 * n + 2),
        ("/auxlayer/extra", 2 * n + 2..4 * n + 2),
    ];
    for (topic, range) in arrays {
        let msgs = &topics[topic];
        assert_eq!(msgs.len(), rows, "{topic}");
        for (k, (log, publish, seq, data)) in msgs.iter().enumerate() {
            assert_eq!(*log, (tr.t[k] * 1e9).round() as u64, "{topic} row {k}");
            assert_eq!(publish, log);
            assert_eq!(*seq as usize, k + 1);
            let m = Float64MultiArray::decode(data).unwrap();
            assert!(m.dim.is_empty());
            assert_eq!(m.data, tr.y[k][range.clone()], "{topic} row {k}");
        }
    }
    let attack = &topics["/auxlayer/attack"];
    assert_eq!(attack.len(), rows);
    for (k, (_, _, _, data)) in attack.iter().enumerate() {
        assert_eq!(
            Float64MultiArray::decode(data).unwrap().data,
            [tr.d_norm[k]]
        );
    }
    for i in 0..n {
        let msgs = &topics[&format!("/robot{}/pose", i + 1)];
        assert_eq!(msgs.len(), rows);
        for (k, (log, _, _, data)) in msgs.iter().enumerate() {
            let y = &tr.y[k];
            let p = Pose2D::decode(data).unwrap();
            assert_eq!(*log, (tr.t[k] * 1e9).round() as u64);
            assert_eq!(
                p,
                Pose2D {
                    x: y[2 * n + 2 + 2 * i],
                    y: y[2 * n + 3 + 2 * i],
                    theta: Unicycle::heading(y[i]),
                }
            );
            assert!((0.0..std::f64::consts::TAU).contains(&p.theta));
        }
    }
    let ev = &topics["/auxlayer/events"];
    assert!(!run.events.is_empty());
    assert_eq!(ev.len(), run.events.len());
    let mut per_sender = BTreeMap::new();
    for (e, (log, _, _, data)) in run.events.iter().zip(ev) {
        let m = Event::decode(data).unwrap();
        assert_eq!(m.t.to_bits(), e.t.to_bits());
        assert_eq!(m.layer, e.layer.name());
        assert_eq!(m.agent, e.agent.map_or(0, |a| a.get()));
        let c = per_sender.entry((m.layer.clone(), m.agent)).or_insert(0u64);
        *c += 1;
        assert_eq!(m.sequence, *c);
        assert_eq!(*log, (e.t * 1e9).round() as u64);
    }
    // Messages come in time order within the file.
    let bytes = std::fs::read(&path).unwrap();
    let times: Vec<u64> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().log_time)
        .collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    // No partial file is left beside it.
    let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, [std::ffi::OsString::from("robots.mcap")]);
}

#[test]
fn wall_clock_log_times_follow_the_start_and_the_time_scale() {
    let c = LogClock::Wall {
        start_ns: 1_700_000_000_000_000_000,
        time_scale: 2.0,
    };
    assert_eq!(c.log_time(0.0), Some(1_700_000_000_000_000_000));
    assert_eq!(c.log_time(3.0), Some(1_700_000_001_500_000_000));
    assert_eq!(LogClock::Epoch.log_time(1.25e-9), Some(1));
    assert_eq!(LogClock::Epoch.log_time(60.0), Some(60_000_000_000));
    assert_eq!(LogClock::Epoch.log_time(-1.0), None);
    assert_eq!(LogClock::Epoch.log_time(f64::NAN), None);
    assert_eq!(LogClock::Epoch.log_time(1e300), None);
}

#[test]
fn an_unwritable_path_is_an_error_naming_it() {
    let sc = robots();
    let mut run = simulate(&sc);
    run.trajectory.t.truncate(1);
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "").unwrap();
    let path = blocker.join("run.mcap");
    let e = write_run(
        &path,
        &sc,
        &run,
        RunMessages {
            events: &[],
            clock: LogClock::Epoch,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
}

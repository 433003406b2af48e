//! The live channels (`auxlayer_ros::live`, what a Foxglove server advertises) are those
//! of the MCAP recording: the same topics in the same order, schema names and texts,
//! encodings and column names; and the messages made from a run's rows are the
//! recording's, byte for byte, at the same log times.

use auxlayer::trigger::Layer;
use auxlayer::{simulate, Run, Scenario};
use auxlayer_ros::live::{ChannelSpec, LiveChannels, Shape};
use auxlayer_ros::record::{number_events, write_run, LogClock, RunMessages};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn scenario(file: &str, set: &[&str]) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::from_path(&p, &set).expect("the scenario loads")
}

type Channel = (
    String,
    String,
    String,
    String,
    String,
    BTreeMap<String, String>,
);
/// Messages by topic: (log time, data).
type Messages = BTreeMap<String, Vec<(u64, Vec<u8>)>>;

/// The recording's channels in id order: topic, schema name, schema encoding, schema
/// text, message encoding, metadata; and its messages by topic: (log time, data).
fn recording(sc: &Scenario, run: &Run) -> (Vec<Channel>, Messages) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let events = number_events(run);
    let extra = RunMessages {
        events: &events,
        clock: LogClock::Epoch,
    };
    write_run(&path, sc, run, extra).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut channels: Vec<_> = summary.channels.values().cloned().collect();
    channels.sort_by_key(|c| c.id);
    let channels = channels
        .iter()
        .map(|c| {
            let s = c.schema.as_ref().unwrap();
            (
                c.topic.clone(),
                s.name.clone(),
                s.encoding.clone(),
                String::from_utf8(s.data.to_vec()).unwrap(),
                c.message_encoding.clone(),
                c.metadata.clone(),
            )
        })
        .collect();
    let mut messages = Messages::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.to_vec()));
    }
    (channels, messages)
}

fn live_channels(live: &LiveChannels) -> Vec<Channel> {
    live.specs()
        .iter()
        .map(|s| {
            (
                s.topic.clone(),
                s.message.name.to_string(),
                ChannelSpec::SCHEMA_ENCODING.to_string(),
                s.message.ros2msg(),
                ChannelSpec::ENCODING.to_string(),
                s.metadata.clone(),
            )
        })
        .collect()
}

/// A run's row `k` as a layer node's feed row: `t`, the state, the internal variables
/// (when the rule has them), (physical) the extra states, `d_norm`.
fn feed_row(sc: &Scenario, run: &Run, layer: Layer, k: usize) -> Vec<f64> {
    let tr = &run.trajectory;
    let c = &tr.columns;
    let y = &tr.y[k];
    let n = c.n();
    let mut r = vec![tr.t[k]];
    let (state, internal) = match layer {
        Layer::Physical => (0..n, c.eta()..c.nu()),
        Layer::Auxiliary => (n..2 * n, c.nu()..c.extra_start()),
    };
    r.extend_from_slice(&y[state]);
    if auxlayer::trigger::EventRule::has_internal(&sc.trigger) {
        r.extend_from_slice(&y[internal]);
    }
    if layer == Layer::Physical {
        r.extend_from_slice(&y[c.extra_start()..c.extra_start() + c.extra]);
    }
    r.push(tr.d_norm[k]);
    r
}

fn check(sc: &Scenario, topics: usize) {
    let run = simulate(sc);
    assert!(run.termination.completed());
    assert_eq!(
        run.trajectory.columns.n(),
        sc.agents(),
        "every agent recorded"
    );
    let (recorded, messages) = recording(sc, &run);
    let live = LiveChannels::new(Shape::of(sc));
    assert_eq!(live_channels(&live), recorded);
    assert_eq!(recorded.len(), topics);
    // Every row's messages, then every event's: those of the recording.
    let mut got = Messages::new();
    let mut out = Vec::new();
    for k in 0..run.trajectory.t.len() {
        for layer in [Layer::Physical, Layer::Auxiliary] {
            let row = feed_row(sc, &run, layer, k);
            assert_eq!(row.len(), live.shape().row_len(layer));
            let from = out.len();
            live.row(layer, &row, LogClock::Epoch, &mut out);
            let own = live.of_layer(layer);
            assert!(out[from..].iter().all(|m| own.contains(&m.0)), "{layer:?}");
        }
    }
    for &(t, layer, agent, seq) in &number_events(&run) {
        let e = live.event(layer, (t, agent, seq), LogClock::Epoch);
        assert!(e.iter().all(|m| live.of_layer(layer).contains(&m.0)));
        out.extend(e);
    }
    // Each layer's node publishes its own channels; the events channel is both's.
    let mut both = live.of_layer(Layer::Physical);
    both.extend(live.of_layer(Layer::Auxiliary));
    both.sort_unstable();
    both.dedup();
    assert_eq!(both, (0..live.specs().len()).collect::<Vec<_>>());
    for (ch, log, data) in out.drain(..) {
        got.entry(live.specs()[ch].topic.clone())
            .or_default()
            .push((log, data));
    }
    for v in got.values_mut() {
        v.sort();
    }
    let mut want = messages;
    for v in want.values_mut() {
        v.sort();
    }
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (topic, msgs) in &want {
        assert_eq!(&got[topic], msgs, "{topic}");
    }
}

#[test]
fn robot_channels_and_messages_are_the_recordings() {
    // States, internal variables, extra states, attack, events, three poses.
    check(
        &scenario("paper-robots-attack.toml", &["t_end=4.0"]),
        6 + 1 + 3,
    );
}

#[test]
fn paper_channels_and_messages_are_the_recordings() {
    check(&scenario("paper-simulation.toml", &["t_end=4.0"]), 6);
}

#[test]
fn a_rule_without_internal_variables_has_no_internal_channels() {
    let sc = scenario(
        "paper-simulation.toml",
        &["t_end=2.0", "trigger={kind=\"periodic\", h=0.05}"],
    );
    let live = LiveChannels::new(Shape::of(&sc));
    assert!(live.specs().iter().all(|s| !s.topic.ends_with("/internal")));
    check(&sc, 4);
}

#[test]
fn a_row_of_the_wrong_length_gives_no_message() {
    let sc = scenario("paper-simulation.toml", &[]);
    let live = LiveChannels::new(Shape::of(&sc));
    let mut out = Vec::new();
    live.row(Layer::Physical, &[0.0, 1.0], LogClock::Epoch, &mut out);
    assert!(out.is_empty());
}

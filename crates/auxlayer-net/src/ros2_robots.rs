//! The zenoh side of external robots (`--ros2 --robots external`): a subscription to
//! each robot's pose (`/robot<i>/pose`, `geometry_msgs/msg/Pose2D`, or with
//! `ros2.pose = "odometry"` `/robot<i>/odom`, `nav_msgs/msg/Odometry`) and a publisher of
//! its command (`/robot<i>/cmd_vel`, `geometry_msgs/msg/Twist`: `linear.x = v`,
//! `angular.z = w`), in rmw_zenoh's format, on the physical node's session. What the
//! reports mean and what is refused is `crate::robots`; the tick loop calls
//! [`RobotLink::before_tick`] and [`RobotLink::after_tick`] around each controller tick,
//! so the commands go out at the controller rate.

use crate::config::Ros2Config;
use crate::error::{NetError, Result};
use crate::node::LayerNode;
use crate::robots::{ExternalRobots, Pose, RobotCounts};
use crate::wire::now_ns;
use auxlayer_ros::msg::{Message, Odometry, Pose2D, Twist};
use auxlayer_ros::rmw::{
    dds_type_name, qualified_topic, EntityKind, PublisherState, Qos, Token, TopicInfo,
};
use std::sync::{Arc, Mutex};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

struct CmdPub {
    zenoh: zenoh::pubsub::Publisher<'static>,
    state: PublisherState,
    _token: zenoh::liveliness::LivelinessToken,
}

/// The robots' subscriptions and command publishers.
pub struct RobotLink {
    robots: Arc<Mutex<ExternalRobots>>,
    cmd: Vec<CmdPub>,
    started: bool,
    leaf: &'static str,
    domain: u32,
    _sub: zenoh::pubsub::Subscriber<()>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

fn rerr<E: std::fmt::Display>(e: E) -> NetError {
    NetError::Config(format!("ROS 2: {e}"))
}

/// The robot number in a data key `<domain>/<ns...>/robot<i>/pose/...`, if any.
fn robot_of(key: &str, prefix: &str) -> Option<u64> {
    let rest = key.strip_prefix(prefix)?;
    let chunk = rest.split('/').next()?;
    chunk.strip_prefix("robot")?.parse().ok()
}

impl RobotLink {
    /// Declares the pose subscriptions and the command publishers of the robots of `sc`
    /// for the node `node` (entity ids from `first_id` on).
    pub fn start(
        session: &zenoh::Session,
        cfg: &Ros2Config,
        sc: &auxlayer::Scenario,
        node: &Token,
        first_id: u64,
        timeout_s: f64,
    ) -> Result<RobotLink> {
        // Pose2D on /robot<i>/pose, or Odometry on /robot<i>/odom (the heading is the
        // orientation's rotation about z).
        let odometry = cfg.pose == "odometry";
        let (leaf, report_type) = if odometry {
            ("odom", Odometry::TYPE)
        } else {
            ("pose", Pose2D::TYPE)
        };
        let mut robots = ExternalRobots::new(sc, timeout_s, now_ns())?;
        robots.reports_on(leaf);
        let n = robots.len();
        let distro = cfg.distro();
        let mut id = first_id;
        let mut tokens = Vec::new();
        for i in 1..=n {
            let topic = qualified_topic(&cfg.namespace, &format!("robot{i}/pose")).map_err(rerr)?;
            let info =
                TopicInfo::new(&topic, &Pose2D::TYPE, distro, Qos::ROS_DEFAULT).map_err(rerr)?;
            let tok = node.endpoint(id, EntityKind::Subscription, info);
            id += 1;
            tokens.push(
                session
                    .liveliness()
                    .declare_token(tok.key())
                    .wait()
                    .map_err(rerr)?,
            );
        }
        // Every robot's reports on one subscriber, any type hash (Jazzy or Humble robots).
        let ns = cfg.namespace.trim_matches('/');
        let prefix = if ns.is_empty() {
            format!("{}/", cfg.domain)
        } else {
            format!("{}/{ns}/", cfg.domain)
        };
        let key = format!(
            "{prefix}robot$*/{leaf}/{}/*",
            dds_type_name(report_type.name).map_err(rerr)?
        );
        let shared = Arc::new(Mutex::new(robots));
        let s2 = shared.clone();
        let sub = session
            .declare_subscriber(key)
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |s| {
                let now = now_ns();
                let robot = robot_of(s.key_expr().as_str(), &prefix).unwrap_or(0);
                let mut r = s2.lock().expect("robots lock");
                let bytes = s.payload().to_bytes();
                let pose = if odometry {
                    Odometry::decode(&bytes).map(|o| Pose2D {
                        x: o.position.x,
                        y: o.position.y,
                        theta: o.yaw(),
                    })
                } else {
                    Pose2D::decode(&bytes)
                };
                match pose {
                    Ok(p) => {
                        let _ = r.report(
                            robot,
                            Pose {
                                x: p.x,
                                y: p.y,
                                theta: p.theta,
                            },
                            now,
                        );
                    }
                    // Bytes that are no Pose2D are as useless as a NaN.
                    Err(_) => {
                        let nan = Pose {
                            x: f64::NAN,
                            y: f64::NAN,
                            theta: f64::NAN,
                        };
                        let _ = r.report(robot, nan, now);
                    }
                }
            })
            .wait()
            .map_err(rerr)?;
        let mut cmd = Vec::new();
        for i in 1..=n {
            let topic =
                qualified_topic(&cfg.namespace, &format!("robot{i}/cmd_vel")).map_err(rerr)?;
            let state =
                PublisherState::new(node, id, &topic, &Twist::TYPE, distro, Qos::ROS_DEFAULT)
                    .map_err(rerr)?;
            id += 1;
            let zenoh = session
                .declare_publisher(state.data_key.clone())
                .congestion_control(CongestionControl::Drop)
                .wait()
                .map_err(rerr)?;
            let token = session
                .liveliness()
                .declare_token(state.token.key())
                .wait()
                .map_err(rerr)?;
            cmd.push(CmdPub {
                zenoh,
                state,
                _token: token,
            });
        }
        Ok(RobotLink {
            robots: shared,
            cmd,
            started: false,
            leaf,
            domain: cfg.domain,
            _sub: sub,
            _tokens: tokens,
        })
    }

    /// Waits until every robot has an applied report, at most `limit`; an error names
    /// the robots still missing and what was refused meanwhile.
    pub fn wait_first_reports(&self, limit: std::time::Duration) -> Result<()> {
        let t0 = std::time::Instant::now();
        loop {
            let missing = self.robots.lock().expect("robots lock").missing();
            if missing.is_empty() {
                return Ok(());
            }
            if t0.elapsed() > limit {
                let c = self.counts();
                let names: Vec<String> = missing.iter().map(|i| format!("robot {i}")).collect();
                return Err(NetError::Robots(format!(
                    "no pose report from {} after {} s (reports refused: {} not finite, {} from robots the scenario does not have): are the robots publishing /robot<i>/{} on domain {}?",
                    names.join(", "),
                    limit.as_secs(),
                    c.not_finite.iter().sum::<u64>(),
                    c.unknown_robot,
                    self.leaf,
                    self.domain,
                )));
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }

    /// Before the tick at run time `tk`: integrates the node to `tk`, then puts the
    /// robots' reported states in; an error names a robot silent for too long.
    pub fn before_tick(&mut self, node: &mut LayerNode, tk: f64) -> Result<()> {
        let now = now_ns();
        let r = &mut *self.robots.lock().expect("robots lock");
        if !self.started {
            // The timeout counts from the run's first tick.
            r.start_at(now);
            self.started = true;
        }
        r.check(now)?;
        node.advance(tk);
        r.apply(node);
        Ok(())
    }

    /// After the tick: each robot's command `(v, w)`.
    pub fn after_tick(&mut self, node: &LayerNode) {
        let cmds = self.robots.lock().expect("robots lock").commands(node);
        let now = now_ns().min(i64::MAX as u64) as i64;
        for (p, (v, w)) in self.cmd.iter_mut().zip(cmds) {
            let a = p.state.next_attachment(now);
            let _ = p
                .zenoh
                .put(Twist::unicycle(v, w).encode())
                .attachment(a.encode().to_vec())
                .wait();
        }
    }

    /// What was applied, refused and sent.
    pub fn counts(&self) -> RobotCounts {
        self.robots.lock().expect("robots lock").counts.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::robot_of;

    #[test]
    fn the_robot_number_is_read_from_the_key() {
        let k = "0/robot2/pose/geometry_msgs::msg::dds_::Pose2D_/RIHS01_x";
        assert_eq!(robot_of(k, "0/"), Some(2));
        assert_eq!(robot_of("0/lab/robot17/pose/t/h", "0/lab/"), Some(17));
        assert_eq!(robot_of("0/robotx/pose/t/h", "0/"), None);
        assert_eq!(robot_of("1/robot2/pose/t/h", "0/"), None);
    }
}

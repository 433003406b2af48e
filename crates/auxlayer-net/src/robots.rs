//! External robots, without I/O (`--robots external`, `docs/NETWORK.md`): the physical
//! node takes each robot's state from the robot's own pose reports instead of
//! integrating the unicycle, and commands it with the unicycle's `(v, w)`.
//!
//! Robot `i`'s agent state is its angular position on its circle, `x_i = th_i - pi/2`
//! (MODEL.md §9: the heading is tangent to the circle), from its reported heading
//! `th_i`. Angles are real numbers, not wrapped: the first report fixes the branch
//! nearest the scenario's `physical.initial[i]`, each later one the branch nearest the
//! previous angle (continuous unwrapping). A report that is not finite, or that names a
//! robot the scenario does not have, is counted and not applied; a robot without a
//! report for `[network] robot_timeout` seconds of wall time (counted from the run's
//! start until its first report) ends the run with an error naming it.

use crate::error::{NetError, Result};
use crate::node::LayerNode;
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, TAU};

/// A robot's report: position (m) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
}

/// Why a report was not applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// A value is NaN or infinite.
    NotFinite,
    /// The scenario has no robot of that number (1-based).
    UnknownRobot(u64),
}

/// What the robots did, for `robots.json` and the command's last lines.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RobotCounts {
    /// Reports applied, per robot.
    pub applied: Vec<u64>,
    /// Reports refused as not finite, per robot.
    pub not_finite: Vec<u64>,
    /// Reports naming a robot the scenario does not have.
    pub unknown_robot: u64,
    /// Commands sent, per robot.
    pub commands: Vec<u64>,
}

/// The robots' latest reports and the unwrapped angles.
#[derive(Debug, Clone)]
pub struct ExternalRobots {
    initial: Vec<f64>,
    radii: Vec<f64>,
    angle: Vec<Option<f64>>,
    position: Vec<(f64, f64)>,
    last_ns: Vec<Option<u64>>,
    since_ns: u64,
    timeout_ns: u64,
    timeout_s: f64,
    leaf: &'static str,
    /// What was applied and refused.
    pub counts: RobotCounts,
}

/// The angle nearest `near` that differs from `a` by a whole number of turns.
pub fn unwrap_near(a: f64, near: f64) -> f64 {
    a + TAU * ((near - a) / TAU).round()
}

impl ExternalRobots {
    /// The robots of `sc` (a unicycle scenario), waiting for reports from `start_ns`.
    pub fn new(sc: &auxlayer::Scenario, timeout_s: f64, start_ns: u64) -> Result<Self> {
        let Some(u) = &sc.robots else {
            return Err(NetError::Robots("network.ros2.robots = \"external\" drives robots: the scenario needs [dynamics] kind = \"unicycle\"".into()));
        };
        let n = u.radii.len();
        Ok(ExternalRobots {
            initial: sc.initial_x.clone(),
            radii: u.radii.clone(),
            angle: vec![None; n],
            position: vec![(f64::NAN, f64::NAN); n],
            last_ns: vec![None; n],
            since_ns: start_ns,
            timeout_ns: (timeout_s * 1e9) as u64,
            timeout_s,
            leaf: "pose",
            counts: RobotCounts {
                applied: vec![0; n],
                not_finite: vec![0; n],
                unknown_robot: 0,
                commands: vec![0; n],
            },
        })
    }

    /// The number of robots.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// The reports come on `/robot<i>/<leaf>` (`pose`, or `odom` for odometry): what
    /// the messages name.
    pub fn reports_on(&mut self, leaf: &'static str) {
        self.leaf = leaf;
    }

    /// The timeout counts from `start_ns` for robots that have not reported yet.
    pub fn start_at(&mut self, start_ns: u64) {
        self.since_ns = start_ns;
    }

    /// A report of robot `robot` (1-based) received at wall time `now_ns`.
    pub fn report(&mut self, robot: u64, p: Pose, now_ns: u64) -> Result<(), Refused> {
        let Some(i) = (robot as usize)
            .checked_sub(1)
            .filter(|&i| i < self.len() && robot >= 1)
        else {
            self.counts.unknown_robot += 1;
            return Err(Refused::UnknownRobot(robot));
        };
        if !(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()) {
            self.counts.not_finite[i] += 1;
            return Err(Refused::NotFinite);
        }
        let raw = p.theta - FRAC_PI_2;
        let near = self.angle[i].unwrap_or(self.initial[i]);
        self.angle[i] = Some(unwrap_near(raw, near));
        self.position[i] = (p.x, p.y);
        self.last_ns[i] = Some(now_ns);
        self.counts.applied[i] += 1;
        Ok(())
    }

    /// The robots (1-based) without an applied report yet.
    pub fn missing(&self) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.angle[i].is_none())
            .map(|i| i + 1)
            .collect()
    }

    /// The robot's agent state from its reports, if it has reported.
    pub fn angle(&self, i: usize) -> Option<f64> {
        self.angle.get(i).copied().flatten()
    }

    /// An error naming the first robot silent for longer than the timeout at `now_ns`.
    pub fn check(&self, now_ns: u64) -> Result<()> {
        for (i, last) in self.last_ns.iter().enumerate() {
            let since = last.unwrap_or(self.since_ns);
            if now_ns.saturating_sub(since) > self.timeout_ns {
                let what = if last.is_some() {
                    "no pose report"
                } else {
                    "no pose report yet"
                };
                let mut refused = Vec::new();
                if self.counts.not_finite[i] > 0 {
                    refused.push(format!(
                        "{} of its reports refused as not finite",
                        self.counts.not_finite[i]
                    ));
                }
                if self.counts.unknown_robot > 0 {
                    refused.push(format!(
                        "{} reports refused from robots the scenario does not have",
                        self.counts.unknown_robot
                    ));
                }
                let refused = if refused.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", refused.join("; "))
                };
                return Err(NetError::Robots(format!(
                    "robot {} (/robot{}/{}): {what} for {:.3} s, more than network.robot_timeout = {} s{refused}",
                    i + 1,
                    i + 1,
                    self.leaf,
                    now_ns.saturating_sub(since) as f64 * 1e-9,
                    self.timeout_s
                )));
            }
        }
        Ok(())
    }

    /// Puts every reported robot's state into the node.
    pub fn apply(&self, node: &mut LayerNode) {
        for i in 0..self.len() {
            if let Some(x) = self.angle[i] {
                node.set_robot(i, x, self.position[i]);
            }
        }
    }

    /// The commands `(v, w)` of the robots now: the turn rate after saturation and the
    /// speed `v = r w` that keeps a robot on its circle (MODEL.md §9).
    pub fn commands(&mut self, node: &LayerNode) -> Vec<(f64, f64)> {
        let w = node.robot_rates();
        (0..self.len())
            .map(|i| {
                self.counts.commands[i] += 1;
                (self.radii[i] * w[i], w[i])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::NodeSettings;
    use auxlayer_core::Layer;
    use std::sync::Arc;

    fn robots_scenario() -> Arc<auxlayer::Scenario> {
        let text = include_str!("../../../scenarios/paper-robots-attack.toml");
        let path = std::path::Path::new("r.toml");
        Arc::new(
            crate::config::load_text(text, path, "r", &[])
                .unwrap()
                .scenario,
        )
    }

    fn pose_at(x: f64) -> Pose {
        Pose {
            x: x.cos(),
            y: x.sin(),
            theta: (x + FRAC_PI_2).rem_euclid(TAU),
        }
    }

    #[test]
    fn the_first_report_takes_the_branch_nearest_the_initial_angle_then_unwraps() {
        let sc = robots_scenario();
        let mut r = ExternalRobots::new(&sc, 1.0, 0).unwrap();
        // Robot 3 starts at 4.0 rad: a heading of 4.0 + pi/2 - 2 pi is read as 4.0.
        r.report(3, pose_at(4.0), 1).unwrap();
        assert!((r.angle(2).unwrap() - 4.0).abs() < 1e-12);
        // Going on past 2 pi, the wrapped heading keeps the angle continuous.
        for k in 0..40 {
            let x = 4.0 + 0.1 * k as f64;
            r.report(3, pose_at(x), 2 + k).unwrap();
            assert!((r.angle(2).unwrap() - x).abs() < 1e-9, "{x}");
        }
        assert_eq!(r.counts.applied[2], 41);
        assert_eq!(r.angle(0), None, "robot 1 has not reported");
        assert_eq!(r.missing(), vec![1, 2]);
    }

    #[test]
    fn reports_that_are_not_finite_or_name_no_robot_are_counted_not_applied() {
        let sc = robots_scenario();
        let mut r = ExternalRobots::new(&sc, 1.0, 0).unwrap();
        r.report(1, pose_at(0.3), 1).unwrap();
        let bad = Pose {
            theta: f64::NAN,
            ..pose_at(0.5)
        };
        assert_eq!(r.report(1, bad, 2), Err(Refused::NotFinite));
        let inf = Pose {
            x: f64::INFINITY,
            ..pose_at(0.5)
        };
        assert_eq!(r.report(1, inf, 2), Err(Refused::NotFinite));
        assert_eq!(r.report(4, pose_at(0.5), 2), Err(Refused::UnknownRobot(4)));
        assert_eq!(r.report(0, pose_at(0.5), 2), Err(Refused::UnknownRobot(0)));
        assert!((r.angle(0).unwrap() - 0.3).abs() < 1e-12, "unchanged");
        assert_eq!(r.counts.not_finite, vec![2, 0, 0]);
        assert_eq!(r.counts.unknown_robot, 2);
        assert_eq!(r.counts.applied, vec![1, 0, 0]);
    }

    #[test]
    fn a_silent_robot_is_named_after_the_timeout() {
        let sc = robots_scenario();
        let s = 1_000_000_000u64;
        let mut r = ExternalRobots::new(&sc, 1.0, 10 * s).unwrap();
        for i in 1..=3 {
            r.report(i, pose_at(1.0), 10 * s).unwrap();
        }
        assert!(
            r.check(11 * s).is_ok(),
            "exactly the timeout is not beyond it"
        );
        r.report(1, pose_at(1.0), 11 * s).unwrap();
        r.report(3, pose_at(1.0), 11 * s).unwrap();
        let e = r.check(11 * s + 1).unwrap_err().to_string();
        assert!(
            e.starts_with("robot 2 (/robot2/pose): no pose report for 1.000 s"),
            "{e}"
        );
        assert!(e.contains("network.robot_timeout = 1 s"), "{e}");
        // A robot that never reports is named too, counted from the start.
        let quiet = ExternalRobots::new(&sc, 0.5, 10 * s).unwrap();
        let e = quiet.check(10 * s + s).unwrap_err().to_string();
        assert!(
            e.contains("robot 1") && e.contains("no pose report yet"),
            "{e}"
        );
        // The message says why when reports came but were refused.
        let mut nan = ExternalRobots::new(&sc, 1.0, 10 * s).unwrap();
        let bad = Pose {
            theta: f64::NAN,
            ..pose_at(1.0)
        };
        for i in 1..=3 {
            let _ = nan.report(i, if i == 2 { bad } else { pose_at(1.0) }, 11 * s);
        }
        let _ = nan.report(9, pose_at(1.0), 11 * s);
        let e = nan.check(11 * s + 1).unwrap_err().to_string();
        assert!(
            e.starts_with("robot 2 (/robot2/pose): no pose report yet"),
            "{e}"
        );
        assert!(e.contains("(1 of its reports refused as not finite; 1 reports refused from robots the scenario does not have)"), "{e}");
    }

    #[test]
    fn the_node_takes_the_reported_state_and_commands_the_saturated_law() {
        let sc = robots_scenario();
        let settings = NodeSettings::of(&sc, &crate::config::NetworkConfig::default());
        let mut node = LayerNode::new(sc.clone(), Layer::Physical, settings).unwrap();
        let mut r = ExternalRobots::new(&sc, 1.0, 0).unwrap();
        let xs = [0.7, 2.5, 3.9];
        for (i, &x) in xs.iter().enumerate() {
            r.report(i as u64 + 1, pose_at(x), 1).unwrap();
        }
        r.apply(&mut node);
        for (i, &x) in xs.iter().enumerate() {
            assert!((node.state[i] - x).abs() < 1e-12);
            assert!((node.extra[2 * i] - x.cos()).abs() < 1e-12);
        }
        let u = sc.robots.as_ref().unwrap();
        let cmds = r.commands(&node);
        let w = node.robot_rates();
        for (i, &(v, wi)) in cmds.iter().enumerate() {
            assert_eq!(wi, w[i]);
            assert!(wi.abs() <= u.turn_limit[i]);
            assert_eq!(v, u.radii[i] * wi);
        }
        // The rates are those of the state the robots reported: moving robot 1 changes
        // the law's input (all-to-all graph).
        r.report(1, pose_at(1.7), 2).unwrap();
        r.apply(&mut node);
        assert_ne!(node.robot_rates(), w);
        assert_eq!(r.counts.commands, vec![1, 1, 1]);
    }

    #[test]
    fn a_scenario_without_robots_is_refused() {
        let text = include_str!("../../../scenarios/paper-simulation.toml");
        let path = std::path::Path::new("p.toml");
        let sc = crate::config::load_text(text, path, "p", &[])
            .unwrap()
            .scenario;
        let e = ExternalRobots::new(&sc, 1.0, 0).unwrap_err().to_string();
        assert!(e.contains("unicycle"), "{e}");
    }
}

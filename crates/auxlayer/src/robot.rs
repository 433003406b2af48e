//! Differential-drive robots held on concentric circles (the paper's experiment, MODEL.md §9).
//!
//! Robot i moves on a circle of radius `r_i` about the origin. Its angular position is the
//! consensus state `x_i`; its heading is `th_i = x_i + pi/2` (tangent to the circle), and
//! the linear speed is tied to the turn rate by `v_i = r_i w_i`, so `x_i' = w_i`. The
//! commanded turn rate is the consensus law `u_i`; it is saturated so that none of the
//! limits below is exceeded:
//!
//! - `|v| <= max_speed`: `|w| <= max_speed / r_i`;
//! - `|w| <= max_turn_rate`;
//! - with a wheel base `L` and `max_wheel_speed`: the outer wheel's speed
//!   `|w| (r_i + L/2) <= max_wheel_speed`.
//!
//! Defaults (Khepera IV, K-Team's specification: top speed 0.8 m/s, wheel base 105 mm):
//! `max_speed = 0.8` m/s, `max_turn_rate = 2 * 0.8 / 0.105 = 15.24` rad/s (turning on the
//! spot at top wheel speed), no separate wheel limit.
//!
//! The extra states are the positions `p_i = (px_i, py_i)`, integrated with the unicycle
//! kinematics `p' = v [cos th, sin th]`; they start on the circles at angle `x_i(0)`.
//!
//! Angles: `x_i` is a real number, not wrapped (the paper's consensus is on the real line,
//! and wrapping would make the consensus law discontinuous); headings are wrapped to
//! `[0, 2 pi)` only for display.

use crate::dynamics::AgentDynamics;
use serde::{Deserialize, Serialize};

/// Default top linear speed, m/s (Khepera IV).
pub const DEFAULT_MAX_SPEED: f64 = 0.8;
/// Default wheel base, m (Khepera IV), used for the default turn-rate limit.
pub const KHEPERA_WHEEL_BASE: f64 = 0.105;
/// Default top turn rate, rad/s: both wheels at top speed in opposite directions.
pub const DEFAULT_MAX_TURN_RATE: f64 = 2.0 * DEFAULT_MAX_SPEED / KHEPERA_WHEEL_BASE;

fn default_max_speed() -> f64 {
    DEFAULT_MAX_SPEED
}

fn default_max_turn_rate() -> f64 {
    DEFAULT_MAX_TURN_RATE
}

/// `[dynamics] kind = "unicycle"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnicycleFile {
    /// Circle radius of each robot, m.
    pub radii: Vec<f64>,
    /// Limit on `|v|`, m/s.
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
    /// Limit on `|w|`, rad/s.
    #[serde(default = "default_max_turn_rate")]
    pub max_turn_rate: f64,
    /// Distance between the wheels, m (with `max_wheel_speed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_base: Option<f64>,
    /// Limit on each wheel's speed, m/s (with `wheel_base`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wheel_speed: Option<f64>,
}

/// Robots on circles with saturated turn rates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unicycle {
    /// Circle radii, m.
    pub radii: Vec<f64>,
    /// Effective limit on `|w_i|` of each robot, rad/s (all limits combined).
    pub turn_limit: Vec<f64>,
    /// Limit on `|v|`, m/s.
    pub max_speed: f64,
    /// Limit on `|w|`, rad/s.
    pub max_turn_rate: f64,
    /// Wheel base and wheel-speed limit, when given.
    pub wheels: Option<(f64, f64)>,
}

impl Unicycle {
    /// Robots with the given radii and limits (validated by the scenario).
    pub fn new(
        radii: Vec<f64>,
        max_speed: f64,
        max_turn_rate: f64,
        wheels: Option<(f64, f64)>,
    ) -> Self {
        let turn_limit = radii
            .iter()
            .map(|&r| {
                let mut w = max_turn_rate.min(max_speed / r);
                if let Some((base, wheel)) = wheels {
                    w = w.min(wheel / (r + 0.5 * base));
                }
                w
            })
            .collect();
        Unicycle {
            radii,
            turn_limit,
            max_speed,
            max_turn_rate,
            wheels,
        }
    }

    /// The turn rate robot `i` applies for the commanded `u`.
    #[inline]
    pub fn saturate(&self, i: usize, u: f64) -> f64 {
        u.clamp(-self.turn_limit[i], self.turn_limit[i])
    }

    /// Position of robot `i` at angular position `x` on its circle.
    pub fn position(&self, i: usize, x: f64) -> (f64, f64) {
        (self.radii[i] * x.cos(), self.radii[i] * x.sin())
    }

    /// Heading of a robot at angular position `x`, wrapped to `[0, 2 pi)`.
    pub fn heading(x: f64) -> f64 {
        (x + std::f64::consts::FRAC_PI_2).rem_euclid(std::f64::consts::TAU)
    }
}

impl AgentDynamics for Unicycle {
    fn name(&self) -> &'static str {
        "unicycle"
    }
    fn extra_dim(&self) -> usize {
        2 * self.radii.len()
    }
    fn extra_names(&self) -> Vec<String> {
        (1..=self.radii.len())
            .flat_map(|i| [format!("px{i}"), format!("py{i}")])
            .collect()
    }
    fn initial_extra(&self, x: &[f64]) -> Vec<f64> {
        (0..x.len())
            .flat_map(|i| {
                let (px, py) = self.position(i, x[i]);
                [px, py]
            })
            .collect()
    }
    fn apply(&self, u: &[f64], x: &[f64], _extra: &[f64], dx: &mut [f64], dextra: &mut [f64]) {
        for i in 0..u.len() {
            let w = self.saturate(i, u[i]);
            dx[i] = w;
            let v = self.radii[i] * w;
            let th = x[i] + std::f64::consts::FRAC_PI_2;
            dextra[2 * i] = v * th.cos();
            dextra[2 * i + 1] = v * th.sin();
        }
    }
    fn input_limit(&self, i: usize) -> Option<f64> {
        Some(self.turn_limit[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_combine() {
        let u = Unicycle::new(vec![0.5, 1.3], 0.8, 15.0, Some((0.105, 0.6)));
        assert!((u.turn_limit[0] - (0.6f64 / 0.5525).min(1.6)).abs() < 1e-12);
        assert!((u.turn_limit[1] - (0.8f64 / 1.3).min(0.6 / 1.3525)).abs() < 1e-12);
        assert_eq!(u.saturate(0, 100.0), u.turn_limit[0]);
        assert_eq!(u.saturate(0, -100.0), -u.turn_limit[0]);
        assert_eq!(u.saturate(0, 0.1), 0.1);
    }

    #[test]
    fn velocity_is_tangent_to_the_circle() {
        let u = Unicycle::new(vec![0.9], 0.8, 15.0, None);
        let x = [0.7];
        let p = u.initial_extra(&x);
        let (mut dx, mut dp) = ([0.0], [0.0; 2]);
        u.apply(&[0.3], &x, &p, &mut dx, &mut dp);
        // p . p' = 0 on the circle.
        assert!((p[0] * dp[0] + p[1] * dp[1]).abs() < 1e-15);
        assert!(((dp[0] * dp[0] + dp[1] * dp[1]).sqrt() - 0.9 * 0.3).abs() < 1e-15);
    }
}

//! Outputs of a robot scenario (the paper's experiment): the plane view the overhead camera
//! shows, the angular positions against time with the events of both layers, an animation
//! of the robots on their circles, and the poses as CSV.
//!
//! Angles: the angular position `x_i` is a real number (not wrapped) in the dynamics, the
//! metrics and the time plot, as in the paper. Positions on the circles come from the
//! integrated unicycle states `p_i`, and the heading `th_i = x_i + pi/2` (the robot's body
//! orientation, tangent to its circle) is wrapped to `[0, 2 pi)` only where it is shown
//! or written.

use crate::error::{bail, Context, Result};
use crate::figures::{seconds, BOUND_NAME};
use auxlayer::metrics::transmission_times;
use auxlayer::robot::Unicycle;
use auxlayer::scenario::AttackFile;
use auxlayer::theory;
use auxlayer::trigger::Layer;
use auxlayer::{Run, Scenario};
use auxlayer_plot::{
    number, plane_svg_string, save, save_animation, save_plane, to_svg_string, Figure, Frame,
    Legend, Panel, PlaneScene, Pose, Series, Style,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Number of frames of the animation (fewer when fewer rows were recorded).
pub const ANIMATION_FRAMES: usize = 150;
/// Side of the animation in pixels.
pub const ANIMATION_SIZE: u32 = 600;
/// Target playing time of the animation, milliseconds.
const ANIMATION_PLAY_MS: u32 = 15_000;

/// The recorded motion of the recorded robots (`[output] agents`), one vector per robot.
struct Tracks<'a> {
    robots: &'a Unicycle,
    t: &'a [f64],
    /// The recorded robots, 0-based, in the order of the rows.
    agents: &'a [usize],
    /// Angular positions `x_i` (real, unwrapped).
    x: Vec<Vec<f64>>,
    /// Positions `(px_i, py_i)` from the integrated unicycle states.
    p: Vec<Vec<(f64, f64)>>,
}

impl<'a> Tracks<'a> {
    fn new(sc: &'a Scenario, run: &'a Run) -> Result<Option<Self>> {
        let Some(robots) = sc.robots.as_ref() else {
            return Ok(None);
        };
        let n = sc.agents();
        let tr = &run.trajectory;
        let c = &tr.columns;
        // Rows are [x and z of the recorded robots, the internal variables, px_1, py_1,
        // ..., px_n, py_n]: the positions of every robot, recorded or not.
        let offset = c.extra_start();
        let width = offset + 2 * n;
        if tr.t.is_empty() {
            bail!("the run recorded no rows");
        }
        if let Some(row) = tr.y.iter().find(|r| r.len() < width) {
            bail!(
                "a recorded row has {} values, but {} recorded of {n} robots need {width} (x, z, the internal variables and every robot's position)",
                row.len(),
                c.n()
            );
        }
        let agents = c.agents.as_slice();
        let x = (0..agents.len())
            .map(|k| tr.y.iter().map(|r| r[k]).collect())
            .collect();
        let p = agents
            .iter()
            .map(|&i| {
                tr.y.iter()
                    .map(|r| (r[offset + 2 * i], r[offset + 2 * i + 1]))
                    .collect()
            })
            .collect();
        Ok(Some(Tracks {
            robots,
            t: &tr.t,
            agents,
            x,
            p,
        }))
    }

    fn n(&self) -> usize {
        self.x.len()
    }

    fn pose(&self, k: usize, row: usize) -> Pose {
        let (px, py) = self.p[k][row];
        Pose::new(px, py, Unicycle::heading(self.x[k][row]))
    }

    /// The recorded robots' circles.
    fn radii(&self) -> Vec<f64> {
        self.agents.iter().map(|&i| self.robots.radii[i]).collect()
    }

    /// `robot <i> (<r> m)`, each robot under its own number.
    fn labels(&self) -> Vec<String> {
        self.agents
            .iter()
            .map(|&i| format!("robot {} ({} m)", i + 1, short(self.robots.radii[i])))
            .collect()
    }

    /// The robots' own numbers, 1-based.
    fn numbers(&self) -> impl Iterator<Item = usize> + '_ {
        self.agents.iter().map(|i| i + 1)
    }
}

/// The attacker's target `x_ad`, when the attack is the paper's offset attack.
fn attack_target(sc: &Scenario) -> Option<f64> {
    match &sc.file.attack {
        AttackFile::Offset(a) => Some(a.target),
        _ => None,
    }
}

/// A number of a figure's text, by the one rule of [`number`].
fn short(v: f64) -> String {
    number(v)
}

fn attack_words(sc: &Scenario) -> String {
    match &sc.file.attack {
        AttackFile::None => "no attack".into(),
        AttackFile::Offset(a) => format!("attack x_ad = {}", short(a.target)),
        AttackFile::Constant(_) => "constant attack".into(),
        AttackFile::Sinusoid(_) => "sinusoidal attack".into(),
        AttackFile::Links(_) => "attack on links".into(),
        AttackFile::BoundedRandom(_) => "bounded random attack".into(),
        AttackFile::Replay(_) => "replay attack".into(),
        AttackFile::Dos(_) => "denial of service".into(),
        AttackFile::Byzantine(_) => "byzantine agents".into(),
        AttackFile::Ramp(_) => "ramp attack".into(),
    }
}

fn plane_scene(sc: &Scenario, tr: &Tracks<'_>) -> PlaneScene {
    let last = tr.t.len() - 1;
    PlaneScene {
        title: format!(
            "{}: beta = {}, {}, t = 0 to {} s",
            sc.name,
            short(sc.beta),
            attack_words(sc),
            short(tr.t[last])
        ),
        circles: tr.radii(),
        paths: tr.p.clone(),
        starts: (0..tr.n()).map(|i| tr.pose(i, 0)).collect(),
        ends: (0..tr.n()).map(|i| tr.pose(i, last)).collect(),
        labels: tr.labels(),
        leader_angle: Some(sc.leader),
        target_angle: attack_target(sc),
        unit: "m".into(),
        size: 900,
        // Each robot in its own colour whichever are recorded, as in states.png.
        numbers: tr.agents.to_vec(),
    }
}

/// Inter-event times of one layer: (event time, time since the previous transmission).
fn inter_event(run: &Run, layer: Layer) -> (Vec<f64>, Vec<f64>) {
    let times = transmission_times(run, layer);
    times.windows(2).map(|w| (w[1], w[1] - w[0])).unzip()
}

fn angles_figure(sc: &Scenario, run: &Run, tr: &Tracks<'_>) -> Figure {
    let mut states = Panel::new("angular position x_i [rad]")
        .title("Angular positions (real-valued, not wrapped)")
        .legend(Legend::Right)
        .hline(sc.leader, format!("leader x0 = {} rad", short(sc.leader)));
    if let Some(xad) = attack_target(sc) {
        states = states.hline(xad, format!("attacker's target x_ad = {} rad", short(xad)));
    }
    let styles = [Style::Solid, Style::Dashed, Style::DashDot, Style::Dotted];
    for (i, label) in tr.labels().into_iter().enumerate() {
        states = states.series(
            Series::line(label, tr.t.to_vec(), tr.x[i].clone())
                .style(styles[tr.agents[i] % styles.len()])
                .color(tr.agents[i]),
        );
    }
    let mut fig = Figure::new(
        format!(
            "{}: angular positions and inter-layer events (beta = {}, {})",
            sc.name,
            short(sc.beta),
            attack_words(sc)
        ),
        "time t [s]",
    )
    .panel(states);
    let miet = theory::miet(sc, run.observed.max_dx, run.observed.max_dz);
    // The bound is guaranteed only when the theorem's conditions hold.
    let failed = theory::conditions(sc, Some(run.observed.max_d_norm))
        .iter()
        .any(|c| !c.holds);
    let mark = if failed { " (not guaranteed)" } else { "" };
    for (k, layer) in Layer::BOTH.into_iter().enumerate() {
        let (t, dt) = inter_event(run, layer);
        if t.is_empty() || !dt.iter().any(|v| *v > 0.0) {
            continue;
        }
        let (name, bound) = match layer {
            Layer::Physical => ("physical layer (x sent)", miet.physical),
            Layer::Auxiliary => ("auxiliary layer (z sent)", miet.auxiliary),
        };
        let count = t.len();
        let smallest = dt.iter().copied().fold(f64::INFINITY, f64::min);
        let mut panel = Panel::new("inter-event time [s]")
            .title(format!(
                "Events of the {name}: {count}, smallest interval {} s",
                short(smallest)
            ))
            .log_y(true)
            .legend(Legend::Right)
            .series(
                Series::stems(format!("{} events", layer.name()), t, dt).color(sc.agents() + k),
            );
        if let Some(b) = bound.filter(|b| *b > 0.0 && b.is_finite()) {
            panel = panel.hline(b, format!("{BOUND_NAME} {}{mark}", seconds(b)));
        }
        if let Some(p) = sc.hardware.controller_period {
            panel = panel.hline(p, format!("controller cycle {} s", short(p)));
        }
        fig = fig.panel(panel);
    }
    fig.x_range(0.0, tr.t[tr.t.len() - 1].max(f64::MIN_POSITIVE))
}

/// Indices of about `frames` rows evenly spread in time (the nearest recorded row to each
/// target time), without repeats.
fn frame_rows(t: &[f64], frames: usize) -> Vec<usize> {
    let last = t.len() - 1;
    if t.len() <= frames {
        return (0..t.len()).collect();
    }
    let (t0, t1) = (t[0], t[last]);
    let mut out: Vec<usize> = Vec::with_capacity(frames);
    for k in 0..frames {
        let target = t0 + (t1 - t0) * k as f64 / (frames - 1) as f64;
        let j = t.partition_point(|&v| v < target).min(last);
        let j = if j > 0 && (target - t[j - 1]) < (t[j] - target) {
            j - 1
        } else {
            j
        };
        if out.last() != Some(&j) {
            out.push(j);
        }
    }
    out
}

fn write_csv(path: &Path, tr: &Tracks<'_>) -> Result<()> {
    let n = tr.n();
    let mut s = String::with_capacity(tr.t.len() * (24 + 80 * n));
    s.push('t');
    for i in tr.numbers() {
        let _ = write!(s, ",px{i},py{i},heading{i},x{i}");
    }
    s.push('\n');
    for k in 0..tr.t.len() {
        let _ = write!(s, "{}", tr.t[k]);
        for i in 0..n {
            let (px, py) = tr.p[i][k];
            let x = tr.x[i][k];
            let _ = write!(s, ",{px},{py},{},{x}", Unicycle::heading(x));
        }
        s.push('\n');
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

/// Writes `robots.csv` (see [`write_robot_outputs`]) into `dir` when the scenario has
/// robots, without drawing anything: the data of `run --no-plots`.
pub fn write_robot_csv(sc: &Scenario, run: &Run, dir: &Path) -> Result<Option<PathBuf>> {
    let Some(tr) = Tracks::new(sc, run)? else {
        return Ok(None);
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let csv = dir.join("robots.csv");
    write_csv(&csv, &tr)?;
    Ok(Some(csv))
}

/// Writes the experiment's outputs into `dir` when the scenario has robots: `plane.png`,
/// `plane.svg`, `angles.png`, `angles.svg`, `robots.gif` and `robots.csv` (columns `t`,
/// then `px_i, py_i, heading_i, x_i` per robot; heading wrapped to `[0, 2 pi)`, `x_i` the
/// real-valued angular position). Returns the files written (none without robots).
pub fn write_robot_outputs(sc: &Scenario, run: &Run, dir: &Path) -> Result<Vec<PathBuf>> {
    let Some(tr) = Tracks::new(sc, run)? else {
        return Ok(Vec::new());
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    files.extend(
        save_plane(&plane_scene(sc, &tr), &dir.join("plane")).context("drawing the plane view")?,
    );
    files.extend(
        save(&angles_figure(sc, run, &tr), &dir.join("angles"))
            .context("drawing the angular positions")?,
    );

    let rows = frame_rows(tr.t, ANIMATION_FRAMES);
    let frames: Vec<Frame> = rows
        .iter()
        .map(|&k| Frame {
            t: tr.t[k],
            poses: (0..tr.n()).map(|i| tr.pose(i, k)).collect(),
        })
        .collect();
    let delay = (ANIMATION_PLAY_MS / frames.len().max(1) as u32).clamp(40, 200);
    // Short labels: the robots meet on the leader's ray, where long ones would collide.
    let anim = PlaneScene {
        labels: tr.numbers().map(|i| format!("robot {i}")).collect(),
        size: ANIMATION_SIZE,
        ..plane_scene(sc, &tr)
    };
    let gif = save_animation(&anim, &frames, &dir.join("robots.gif"), delay)
        .context("drawing the animation")?;
    files.push(gif);

    let csv = dir.join("robots.csv");
    write_csv(&csv, &tr)?;
    files.push(csv);
    Ok(files)
}

/// The plane view and the figure of angular positions with events, as plot data (`None`
/// without robots).
pub fn robot_figures(sc: &Scenario, run: &Run) -> Result<Option<(PlaneScene, Figure)>> {
    let Some(tr) = Tracks::new(sc, run)? else {
        return Ok(None);
    };
    Ok(Some((plane_scene(sc, &tr), angles_figure(sc, run, &tr))))
}

/// The experiment's figures as inline SVG documents with their titles (plane view, then
/// angular positions with events), for embedding in a report; empty without robots.
pub fn robot_figures_svg(sc: &Scenario, run: &Run) -> Result<Vec<(String, String)>> {
    let Some(tr) = Tracks::new(sc, run)? else {
        return Ok(Vec::new());
    };
    let plane = plane_svg_string(&plane_scene(sc, &tr)).context("drawing the plane view")?;
    let angles =
        to_svg_string(&angles_figure(sc, run, &tr)).context("drawing the angular positions")?;
    Ok(vec![
        (
            format!("{}: robots on their circles (plane view)", sc.name),
            plane,
        ),
        (
            format!("{}: angular positions and inter-layer events", sc.name),
            angles,
        ),
    ])
}

#[cfg(test)]
mod tests {
    use super::{frame_rows, short};

    #[test]
    fn short_numbers() {
        assert_eq!(short(1.25), "1.25");
        assert_eq!(short(8.0), "8");
        // The one rule of the figures' numbers: six significant digits.
        assert_eq!(short(6.783185307179586), "6.78319");
        assert_eq!(short(-0.00001), "-10⁻⁵");
        assert_eq!(short(0.5), "0.5");
    }

    #[test]
    fn frames_are_spread_and_distinct() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let rows = frame_rows(&t, 101);
        assert_eq!(rows.len(), 101);
        assert_eq!(rows[0], 0);
        assert_eq!(*rows.last().unwrap(), 1000);
        assert!(rows.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(rows[50], 500);
        let few = frame_rows(&t[..5], 150);
        assert_eq!(few, vec![0, 1, 2, 3, 4]);
    }
}

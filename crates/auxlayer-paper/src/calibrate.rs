//! `auxlayer calibrate`: searches the values the paper does not give (`c1, c2, c3`,
//! `Omega`, the initial states, `eta0`, `nu0`) for the ones that bring the six numbers of
//! Table I closest to the paper's, within the paper's constraints
//! `c3 + c1 beta < lmin(Q_x)`, `c2 beta < lmin(Q_z)` (with `lmin` computed from `A`).
//!
//! Loss: the sum over the six numbers of `ln(ours / paper)^2`. Search: seeded uniform
//! sampling of the unit cube the parameters are mapped from, then Nelder-Mead from the
//! best few, all with the adaptive integrator; the finalists are confirmed with the
//! paper's Euler (`dt = 1e-5`) and the best one under Euler is kept.

use crate::error::{bail, Context, Result};
use crate::paper::{self, Integrator, PaperParams, BETAS, TABLE1_AUXILIARY, TABLE1_PHYSICAL};
use crate::Progress;
use auxlayer::metrics::transmission_times;
use auxlayer::number::number;
use auxlayer::rng::SplitMix64;
use auxlayer::scenario::ScenarioFile;
use auxlayer::trigger::Layer;
use auxlayer::{simulate, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Ranges of the search (documented in the report).
pub const X_INIT_RANGE: (f64, f64) = (-10.0, 15.0);
/// Range of the initial auxiliary states.
pub const Z_INIT_RANGE: (f64, f64) = (-10.0, 10.0);
/// Largest `eta0`, `nu0`.
pub const INTERNAL_MAX: f64 = 100.0;
/// `Omega` searched in `[OMEGA_MIN_FRACTION * eps, eps]`.
pub const OMEGA_MIN_FRACTION: f64 = 1e-4;
/// `c1 beta` and `c2 beta` searched in `[C_MIN_FRACTION, C_MAX_FRACTION] * lmin`.
pub const C_MIN_FRACTION: f64 = 1e-3;
/// Upper end (strictly inside the constraint).
pub const C_MAX_FRACTION: f64 = 0.98;

/// The six numbers of one evaluation and its loss.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Evaluation {
    /// Smallest inter-event time of the physical layer, beta = 1, 2.5, 5.
    pub physical: [Option<f64>; 3],
    /// Smallest inter-event time of the auxiliary layer.
    pub auxiliary: [Option<f64>; 3],
    /// Event counts (physical, auxiliary) per beta.
    pub counts: [[usize; 2]; 3],
    /// Whether every run reached its horizon.
    pub completed: bool,
    /// Sum of squared log ratios (a large penalty when a number is missing).
    pub loss: f64,
}

impl Evaluation {
    /// Relative errors `ours / paper - 1`, physical then auxiliary.
    pub fn relative_errors(&self) -> [[Option<f64>; 3]; 2] {
        let rel = |o: Option<f64>, p: f64| o.map(|o| o / p - 1.0);
        [
            [0, 1, 2].map(|k| rel(self.physical[k], TABLE1_PHYSICAL[k])),
            [0, 1, 2].map(|k| rel(self.auxiliary[k], TABLE1_AUXILIARY[k])),
        ]
    }
}

/// Penalty for a number that could not be measured.
const MISSING: f64 = 50.0;

fn min_interval(run: &auxlayer::Run, layer: Layer) -> Option<f64> {
    transmission_times(run, layer)
        .windows(2)
        .map(|w| w[1] - w[0])
        .reduce(f64::min)
}

/// Simulates the three Table I scenarios and scores them.
pub fn evaluate(
    base: &ScenarioFile,
    p: &PaperParams,
    method: Integrator,
    guard: bool,
) -> Evaluation {
    let mut e = Evaluation {
        physical: [None; 3],
        auxiliary: [None; 3],
        counts: [[0; 2]; 3],
        completed: true,
        loss: 0.0,
    };
    for k in 0..3 {
        let mut f = paper::dynamic_file(base, p, k, method);
        if guard {
            // A candidate whose events run away is hopeless: stop it early.
            f.solver.max_events = Some(60_000);
            f.solver.min_interval = Some(1e-6);
        }
        let run = match Scenario::from_file(f, "calibration") {
            Ok(sc) => simulate(&sc),
            Err(_) => {
                e.completed = false;
                e.loss += 2.0 * MISSING;
                continue;
            }
        };
        e.completed &= run.termination.completed();
        e.physical[k] = min_interval(&run, Layer::Physical);
        e.auxiliary[k] = min_interval(&run, Layer::Auxiliary);
        for (j, layer) in Layer::BOTH.iter().enumerate() {
            e.counts[k][j] = run.events.iter().filter(|ev| ev.layer == *layer).count();
        }
        if !run.termination.completed() {
            e.loss += MISSING;
        }
        for (ours, theirs) in [
            (e.physical[k], TABLE1_PHYSICAL[k]),
            (e.auxiliary[k], TABLE1_AUXILIARY[k]),
        ] {
            e.loss += match ours {
                Some(v) if v > 0.0 => (v / theirs).ln().powi(2),
                _ => MISSING,
            };
        }
    }
    e
}

/// The map from the unit cube to the parameters.
#[derive(Debug, Clone)]
pub struct Space {
    /// One set of `c1, c2, c3` for all three gains, or one per gain.
    pub mode: Mode,
    /// Agents.
    pub n: usize,
    /// `lmin(Q_x)` computed from `A`.
    pub lmin_qx: f64,
    /// `lmin(Q_z)` computed from `H`.
    pub lmin_qz: f64,
    /// Horizon.
    pub t_end: f64,
}

fn log_map(u: f64, lo: f64, hi: f64) -> f64 {
    lo * (hi / lo).powf(u.clamp(0.0, 1.0))
}

fn lin_map(u: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * u.clamp(0.0, 1.0)
}

impl Space {
    fn c_slots(&self) -> usize {
        match self.mode {
            Mode::Shared => 1,
            Mode::PerBeta => 3,
        }
    }

    /// Dimension of the search.
    pub fn dim(&self) -> usize {
        2 * self.c_slots() + 1 + 2 * self.n + 2
    }

    /// The parameters of a point of the unit cube.
    pub fn decode(&self, u: &[f64]) -> PaperParams {
        let slots = self.c_slots();
        let mut c1 = [0.0; 3];
        let mut c2 = [0.0; 3];
        let mut c3 = [0.0; 3];
        for k in 0..3 {
            let (s, beta) = match self.mode {
                Mode::Shared => (0, BETAS[2]),
                Mode::PerBeta => (k, BETAS[k]),
            };
            // c1 beta in a fraction of lmin(Q_x); c3 takes half of what remains.
            let c1beta = log_map(u[s], C_MIN_FRACTION, C_MAX_FRACTION) * self.lmin_qx;
            c1[k] = c1beta / beta;
            c2[k] = log_map(u[slots + s], C_MIN_FRACTION, C_MAX_FRACTION) * self.lmin_qz / beta;
            c3[k] = 0.5 * (self.lmin_qx - c1beta);
        }
        let mut i = 2 * slots;
        let omega = log_map(u[i], OMEGA_MIN_FRACTION, 1.0) * paper::EPS;
        i += 1;
        let x_init = (0..self.n)
            .map(|j| lin_map(u[i + j], X_INIT_RANGE))
            .collect();
        i += self.n;
        let z_init = (0..self.n)
            .map(|j| lin_map(u[i + j], Z_INIT_RANGE))
            .collect();
        i += self.n;
        let eta0 = INTERNAL_MAX * u[i].clamp(0.0, 1.0).powi(2);
        let nu0 = INTERNAL_MAX * u[i + 1].clamp(0.0, 1.0).powi(2);
        PaperParams {
            c1,
            c2,
            c3,
            omega,
            x_init,
            z_init,
            eta0,
            nu0,
            t_end: self.t_end,
        }
    }
}

/// One scored point.
#[derive(Debug, Clone)]
struct Point {
    u: Vec<f64>,
    eval: Evaluation,
}

/// Nelder-Mead on the unit cube (points clamped into it), at most `budget` evaluations.
fn nelder_mead<F: Fn(&[f64]) -> Evaluation + Sync>(
    start: &Point,
    step: f64,
    budget: usize,
    f: &F,
    tick: &(dyn Fn() + Sync),
) -> Point {
    let d = start.u.len();
    if budget <= d {
        // Not even the initial simplex fits the budget: no refinement.
        return start.clone();
    }
    let clamp = |v: Vec<f64>| v.into_iter().map(|x| x.clamp(0.0, 1.0)).collect::<Vec<_>>();
    let score = |u: Vec<f64>| {
        let e = f(&u);
        tick();
        Point { u, eval: e }
    };
    let mut simplex = vec![start.clone()];
    // The initial vertices are independent: evaluate them in parallel.
    let vertices: Vec<Vec<f64>> = (0..d)
        .map(|j| {
            let mut u = start.u.clone();
            u[j] = if u[j] + step <= 1.0 {
                u[j] + step
            } else {
                u[j] - step
            };
            clamp(u)
        })
        .collect();
    simplex.extend(vertices.into_par_iter().map(&score).collect::<Vec<_>>());
    let mut used = d;
    let key = |p: &Point| p.eval.loss;
    while used + 2 <= budget {
        simplex.sort_by(|a, b| key(a).total_cmp(&key(b)));
        let best = key(&simplex[0]);
        let worst = key(&simplex[d]);
        if worst - best < 1e-10 {
            break;
        }
        let centroid: Vec<f64> = (0..d)
            .map(|j| simplex[..d].iter().map(|p| p.u[j]).sum::<f64>() / d as f64)
            .collect();
        let along = |t: f64| {
            clamp(
                (0..d)
                    .map(|j| centroid[j] + t * (simplex[d].u[j] - centroid[j]))
                    .collect(),
            )
        };
        let r = score(along(-1.0));
        used += 1;
        if key(&r) < best {
            let e = score(along(-2.0));
            used += 1;
            simplex[d] = if key(&e) < key(&r) { e } else { r };
        } else if key(&r) < key(&simplex[d - 1]) {
            simplex[d] = r;
        } else {
            let c = if key(&r) < worst {
                score(along(-0.5))
            } else {
                score(along(0.5))
            };
            used += 1;
            if key(&c) < worst.min(key(&r)) {
                simplex[d] = c;
            } else {
                // Shrink towards the best vertex, in parallel.
                let b = simplex[0].u.clone();
                let shrunk: Vec<Point> = simplex[1..]
                    .par_iter()
                    .map(|p| {
                        score(clamp(
                            (0..d).map(|j| b[j] + 0.5 * (p.u[j] - b[j])).collect(),
                        ))
                    })
                    .collect();
                used += d;
                simplex.truncate(1);
                simplex.extend(shrunk);
            }
        }
    }
    simplex.sort_by(|a, b| key(a).total_cmp(&key(b)));
    simplex.swap_remove(0)
}

/// What `calibrate` found (written as `calibration.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Calibration {
    /// The command that produced it.
    pub command: String,
    /// Seed.
    pub seed: u64,
    /// Random samples.
    pub samples: usize,
    /// Nelder-Mead evaluations per start.
    pub refine: usize,
    /// Random candidates refined.
    #[serde(default)]
    pub starts: usize,
    /// `shared` or `per-beta`.
    pub mode: String,
    /// Evaluations in all.
    pub evaluations: usize,
    /// Wall time, seconds.
    pub seconds: f64,
    /// `lmin(Q_x)` used in the constraints.
    pub lmin_qx: f64,
    /// `lmin(Q_z)` used in the constraints.
    pub lmin_qz: f64,
    /// The parameters.
    pub params: PaperParams,
    /// The six numbers with the adaptive integrator.
    pub adaptive: Evaluation,
    /// The six numbers with the paper's Euler.
    pub euler: Evaluation,
    /// The best loss of the random phase alone (adaptive).
    pub random_phase_loss: f64,
}

/// One line of Table I: layer, beta, the paper's value, ours (adaptive, Euler) and the
/// relative errors.
pub struct Table1Line {
    /// `physical` or `auxiliary`.
    pub layer: &'static str,
    /// The gain.
    pub beta: f64,
    /// The paper's smallest inter-event time.
    pub paper: f64,
    /// Ours, adaptive integrator.
    pub adaptive: Option<f64>,
    /// Relative error of the adaptive value.
    pub adaptive_rel: Option<f64>,
    /// Ours, Euler dt = 1e-5.
    pub euler: Option<f64>,
    /// Relative error of the Euler value.
    pub euler_rel: Option<f64>,
}

impl Calibration {
    /// The six lines of Table I, physical layer first.
    pub fn table1(&self) -> Vec<Table1Line> {
        let (ra, re) = (
            self.adaptive.relative_errors(),
            self.euler.relative_errors(),
        );
        let mut out = Vec::with_capacity(6);
        for (j, (layer, table)) in [
            ("physical", TABLE1_PHYSICAL),
            ("auxiliary", TABLE1_AUXILIARY),
        ]
        .into_iter()
        .enumerate()
        {
            for k in 0..3 {
                let (adaptive, euler) = if j == 0 {
                    (self.adaptive.physical[k], self.euler.physical[k])
                } else {
                    (self.adaptive.auxiliary[k], self.euler.auxiliary[k])
                };
                out.push(Table1Line {
                    layer,
                    beta: BETAS[k],
                    paper: table[k],
                    adaptive,
                    adaptive_rel: ra[j][k],
                    euler,
                    euler_rel: re[j][k],
                });
            }
        }
        out
    }
}

/// Writes the scenario files of a parameter set into `dir`.
pub fn write_scenarios(
    dir: &Path,
    base: &ScenarioFile,
    p: &PaperParams,
    note: &str,
) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut out = Vec::new();
    let mut files = vec![(
        "beta0.toml".to_string(),
        paper::no_aux_file(base, p, Integrator::Euler),
        "The paper's simulation example without the auxiliary layer (beta = 0): under the offset\nattack every agent goes to x_ad = -5 (paper Fig. \"single_layer\").".to_string(),
    )];
    for k in 0..3 {
        files.push((
            format!("beta{}.toml", BETAS[k]),
            paper::dynamic_file(base, p, k, Integrator::Euler),
            format!(
                "The paper's simulation example with the auxiliary layer, beta = {}, dynamic trigger\n([trigger] kind = \"dynamic\"), forward Euler with dt = 1e-5 (the solver default) as in the paper.\nTable I: smallest inter-event times {} s (physical), {} s (auxiliary).",
                BETAS[k], TABLE1_PHYSICAL[k], TABLE1_AUXILIARY[k]
            ),
        ));
    }
    for (name, f, what) in files {
        let sc = paper::validate(&f)?;
        let header = format!("{what}\n{note}\nRun alone: auxlayer run scenarios/paper/{name}\n(add --set solver.method=adaptive for the adaptive integrator).\n{}", check_lines(&sc));
        let path = dir.join(&name);
        std::fs::write(&path, paper::scenario_text(&f, &header)?)
            .with_context(|| format!("writing {}", path.display()))?;
        out.push(path);
    }
    Ok(out)
}

/// What `auxlayer check` says of a scenario, as its header says it: `check: the
/// theorems' conditions hold` or `check: fails NAME; NAME`, and where check cannot
/// decide a condition without a run, `check --observed: ...` with what it says after
/// simulating (as `check --observed` does).
pub fn check_lines(sc: &auxlayer::Scenario) -> String {
    use auxlayer::theory;
    let verdict = |conditions: Vec<theory::Condition>| {
        let failed: Vec<String> = conditions
            .into_iter()
            .filter(|c| !c.holds)
            .map(|c| c.name)
            .collect();
        if failed.is_empty() {
            "the theorems' conditions hold".to_string()
        } else {
            format!("fails {}", failed.join("; "))
        }
    };
    let mut out = format!("check: {}", verdict(theory::conditions(sc, None)));
    if !theory::observed_only(sc).is_empty() {
        let run = auxlayer::simulate(sc);
        let observed = theory::conditions(sc, Some(run.observed.max_d_norm));
        out.push_str(&format!("\ncheck --observed: {}", verdict(observed)));
    }
    out
}

/// A loss as the report and the terminal write every number ([`number`]).
pub fn loss(v: f64) -> String {
    number(v)
}

/// The losses of a calibration, in the words and the precision of the report:
/// `Loss: 7.69865×10⁻⁵ (Euler), 2.25919×10⁻⁶ (adaptive), 7.56 after the random phase
/// alone`.
pub fn loss_text(c: &Calibration) -> String {
    format!(
        "Loss: {} (Euler), {} (adaptive), {} after the random phase alone",
        loss(c.euler.loss),
        loss(c.adaptive.loss),
        loss(c.random_phase_loss)
    )
}

/// A relative difference as the report and the terminal write it: a signed percentage
/// whose digits are [`number`]'s (`+0.497512%`, `-0.031106%`), `0%` for none, `-` when
/// there is no value.
///
/// A quotient of two numbers equal as written (0.00449 against 0.00449, each parsed or
/// rounded on its own, or an event time located by a root finder to its tolerance) can
/// miss 1 by a residue: below 1e-9 relative that is no difference (Table I's values
/// have six digits at most; `calibrate` printed `+1.10756×10⁻¹⁰%` for two equal ones).
pub fn percent(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| {
        let p = if v.abs() < 1e-9 { 0.0 } else { 100.0 * v };
        let digits = number(p);
        if p > 0.0 {
            format!("+{digits}%")
        } else {
            format!("{digits}%")
        }
    })
}

/// Whether the constants c1, c2, c3 are shared by the gains of Table I.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// One set for beta = 1, 2.5 and 5 (it must satisfy the constraints at beta = 5).
    Shared,
    /// A set per gain, each within that gain's constraints.
    PerBeta,
}

impl Mode {
    /// Name as written on the command line and in `calibration.json`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Shared => "shared",
            Mode::PerBeta => "per-beta",
        }
    }
}

/// What `calibrate` is asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    /// Where to write the best set and `calibration.json`.
    pub out: PathBuf,
    /// Candidates evaluated in the random search (at least 1).
    pub samples: usize,
    /// Seed of the search.
    pub seed: u64,
    /// Shared or per-gain constants.
    pub mode: Mode,
    /// Nelder-Mead evaluations from each of the best random candidates.
    pub refine: usize,
    /// How many of the best random candidates are refined.
    pub starts: usize,
    /// Horizon of the runs, seconds.
    pub t_end: f64,
    /// Also write the best set as the paper scenarios into this folder.
    pub scenarios: Option<PathBuf>,
}

/// What `calibrate` found and the files it wrote.
pub struct Calibrated {
    /// The calibration (also in each folder's `calibration.json`).
    pub calibration: Calibration,
    /// Every file written, folder by folder.
    pub files: Vec<PathBuf>,
}

/// Runs `calibrate` reports through [`Progress`]: one per evaluation with the adaptive
/// integrator, one per finalist confirmed with Euler.
pub fn steps(opts: &Options) -> u64 {
    let starts = opts.starts.max(1).min(opts.samples);
    (opts.samples + starts * opts.refine + starts) as u64
}

/// Runs the search and writes the best set into `opts.out` (and `opts.scenarios`).
pub fn calibrate(a: &Options, progress: &dyn Progress) -> Result<Calibrated> {
    if a.samples == 0 {
        bail!("--samples must be at least 1");
    }
    let started = Instant::now();
    let base = paper::base_file()?;
    let sc = paper::validate(&base)?;
    let space = Space {
        mode: a.mode,
        n: sc.agents(),
        lmin_qx: sc.design.lmin_qx,
        lmin_qz: sc.design.lmin_qz,
        t_end: a.t_end,
    };
    let dim = space.dim();
    if a.refine > 0 && a.refine <= dim {
        bail!(
            "--refine {}: Nelder-Mead's first simplex takes {dim} evaluations (one per calibrated value), so this budget would refine nothing; give 0 (the random search alone) or more than {dim} (default 600)",
            a.refine
        );
    }
    let mut rng = SplitMix64::new(a.seed);
    let cube: Vec<Vec<f64>> = (0..a.samples)
        .map(|_| (0..dim).map(|_| rng.next_f64()).collect())
        .collect();
    let starts = a.starts.max(1).min(a.samples);
    progress.begin(steps(a));
    // The evaluations run: Nelder-Mead may end before its budget (the simplex has
    // shrunk, or no step fits what is left).
    let evaluated = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        evaluated.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        progress.advance(1)
    };
    let objective = |u: &[f64]| evaluate(&base, &space.decode(u), Integrator::Adaptive, true);

    progress.message(&format!("random search over {} candidates", a.samples));
    let mut points: Vec<Point> = cube
        .into_par_iter()
        .map(|u| {
            let eval = objective(&u);
            tick();
            Point { u, eval }
        })
        .collect();
    points.sort_by(|x, y| x.eval.loss.total_cmp(&y.eval.loss));
    let random_phase_loss = points[0].eval.loss;

    progress.message(&format!(
        "Nelder-Mead from the best {starts} (best loss so far {})",
        loss(random_phase_loss)
    ));
    let refined: Vec<Point> = points[..starts]
        .par_iter()
        .map(|p| nelder_mead(p, 0.08, a.refine, &objective, &tick))
        .collect();
    let mut finalists = refined;
    finalists.sort_by(|x, y| x.eval.loss.total_cmp(&y.eval.loss));
    let evaluations = evaluated.load(std::sync::atomic::Ordering::Relaxed);
    // The progress ends at the runs made: these and the confirmations.
    progress.begin((evaluations + finalists.len()) as u64);

    progress.message(&format!(
        "confirming {} finalists with Euler dt = {} (best adaptive loss {})",
        finalists.len(),
        number(paper::DT),
        loss(finalists[0].eval.loss)
    ));
    let confirmed: Vec<(Point, Evaluation)> = finalists
        .into_par_iter()
        .map(|p| {
            let e = evaluate(&base, &space.decode(&p.u), Integrator::Euler, false);
            progress.advance(1);
            (p, e)
        })
        .collect();
    let (best, euler) = confirmed
        .into_iter()
        .min_by(|x, y| x.1.loss.total_cmp(&y.1.loss))
        .expect("at least one start");
    let params = space.decode(&best.u);
    let command = format!(
        "auxlayer calibrate --mode {} --samples {} --refine {} --starts {} --seed {} --t-end {}",
        a.mode.name(),
        a.samples,
        a.refine,
        starts,
        a.seed,
        a.t_end
    );
    let cal = Calibration {
        command: command.clone(),
        seed: a.seed,
        samples: a.samples,
        refine: a.refine,
        starts,
        mode: a.mode.name().into(),
        evaluations,
        seconds: started.elapsed().as_secs_f64(),
        lmin_qx: space.lmin_qx,
        lmin_qz: space.lmin_qz,
        params: params.clone(),
        adaptive: best.eval.clone(),
        euler,
        random_phase_loss,
    };
    let note = format!("Calibrated by `{command}` (see calibration.json).");
    let mut dirs = vec![a.out.clone()];
    if let Some(s) = &a.scenarios {
        dirs.push(s.clone());
    }
    let mut written = Vec::new();
    for dir in &dirs {
        written.extend(write_scenarios(dir, &base, &params, &note)?);
        let json = dir.join("calibration.json");
        std::fs::write(&json, serde_json::to_string_pretty(&cal)? + "\n")
            .with_context(|| format!("writing {}", json.display()))?;
        written.push(json);
    }
    Ok(Calibrated {
        calibration: cal,
        files: written,
    })
}

/// Numbers as a list, each written by [`number`].
fn list(v: &[f64]) -> String {
    let cells: Vec<String> = v.iter().map(|v| number(*v)).collect();
    format!("[{}]", cells.join(", "))
}

/// The six numbers against the paper's, as the terminal shows them (one line each).
pub fn calibration_lines(c: &Calibration) -> Vec<String> {
    let mut lines = vec![format!(
        "calibration ({} c1, c2, c3; {} evaluations, then {} confirmed with Euler, in {} s). {}.",
        c.mode,
        c.evaluations,
        c.starts,
        number(c.seconds),
        loss_text(c)
    )];
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), number);
    let mut rows: Vec<Vec<String>> = vec![[
        "layer", "beta", "paper", "adaptive", "rel", "euler", "rel",
    ]
    .map(String::from)
    .to_vec()];
    for l in c.table1() {
        rows.push(vec![
            l.layer.to_string(),
            l.beta.to_string(),
            number(l.paper),
            fmt(l.adaptive),
            percent(l.adaptive_rel),
            fmt(l.euler),
            percent(l.euler_rel),
        ]);
    }
    // Each column as wide as its widest cell (in characters: a superscript is one), the
    // layer left-aligned, the numbers right-aligned.
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|j| rows.iter().map(|r| r[j].chars().count()).max().unwrap_or(0))
        .collect();
    for r in &rows {
        let cells: Vec<String> = r
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(j, (c, w))| {
                if j == 0 {
                    format!("{c:<w$}")
                } else {
                    format!("{c:>w$}")
                }
            })
            .collect();
        lines.push(cells.join("  "));
    }
    let p = &c.params;
    lines.push(format!(
        "c1 = {}, c2 = {}, c3 = {}, Omega = {}, eta0 = {}, nu0 = {}",
        list(&p.c1),
        list(&p.c2),
        list(&p.c3),
        number(p.omega),
        number(p.eta0),
        number(p.nu0)
    ));
    lines.push(format!("x(0) = {}", list(&p.x_init)));
    lines.push(format!("z(0) = {}", list(&p.z_init)));
    lines.push(
        "(every digit of these values: calibration.json and the scenario files written)".into(),
    );
    lines
}

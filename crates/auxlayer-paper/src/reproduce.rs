//! `auxlayer reproduce`: the paper's simulation section in one command. Runs every
//! scenario (Table I's gains, no auxiliary layer, the static trigger, a sweep over beta)
//! with the paper's Euler and with the adaptive integrator in parallel, the paper's
//! experiment (three robots on circles) in simulation and the comparison with W-MSR,
//! then writes the figures, the tables, the design checks, the scenario files, the
//! experiment's outputs and `report.html`. The runs themselves are planned and executed
//! in [`crate::runs`].

use crate::error::{bail, Context, Error, Result};
use crate::paper::{self, Integrator, BETAS};
use crate::{against, figures, report, robots, Progress};
use auxlayer::output;
use auxlayer::scenario::ScenarioFile;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use crate::runs::{
    execute, experiment_jobs, jobs, load_paper_set, static_from, steady_state, sweep_betas,
    sweep_file, Done, Group, Job, PaperSet, Results, NAMES, WRAPPED_ID,
};

/// The fewest beta values of the trade-off sweep: beta = 0 and two above it, the least
/// the claims on the trend with beta (pairs beta_i < beta_j, both > 0) can be decided on.
pub const MIN_SWEEP_POINTS: usize = 3;

/// What `reproduce` is asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output directory.
    pub out: PathBuf,
    /// Number of beta values in the trade-off sweep over [0, 6] (at least
    /// [`MIN_SWEEP_POINTS`]).
    pub sweep_points: usize,
    /// A folder with the paper scenarios in place of the built-in copies.
    pub scenarios: Option<PathBuf>,
}

/// What `reproduce` did: the runs, the claims and what it wrote.
pub struct Reproduction {
    /// Every run and the paper scenarios they came from.
    pub results: Results,
    /// The checked claims.
    pub claims: Vec<report::Claim>,
    /// Table I and the claims, as the terminal shows them (one line each).
    pub overview: Vec<String>,
    /// The one-line verdict.
    pub verdict: String,
    /// Figures drawn for the simulation section (each as PNG and SVG).
    pub figures: usize,
    /// The scenario files written into `scenarios/`.
    pub scenario_files: usize,
    /// Run folders written into `runs/`.
    pub run_folders: usize,
    /// Robot scenarios written into `experiment/` with plots and an animation.
    pub experiment_folders: usize,
    /// Runs written into `experiment/` with numbers only.
    pub numbers_only: usize,
    /// Seconds from the start of [`reproduce`] to the writing of `report.html`: the
    /// runs, tables and figures, the time the page states.
    pub seconds: f64,
}

impl Reproduction {
    /// The runs that stopped early (a numerical guard), in job order.
    pub fn stopped_early(&self) -> Vec<&Done> {
        self.results
            .done
            .iter()
            .filter(|d| !d.run.termination.completed())
            .collect()
    }
}

/// Steps `reproduce` reports through [`Progress`]: one per run, scenario compared,
/// figure and experiment scenario, and one for the page.
pub fn steps(jobs: usize) -> u64 {
    (jobs + against::CASES.len() + report::FIGURE_COUNT + paper::EXPERIMENT.len() + 1) as u64
}

/// Runs the paper's simulation section and writes everything into `opts.out`.
pub fn reproduce(opts: &Options, progress: &dyn Progress) -> Result<Reproduction> {
    let started = Instant::now();
    if opts.sweep_points < MIN_SWEEP_POINTS {
        bail!(
            "--sweep-points must be at least {MIN_SWEEP_POINTS} (got {}): beta = 0 and two values above it, which the claims on the trend with beta compare",
            opts.sweep_points
        );
    }
    let set = load_paper_set(opts.scenarios.as_deref())?;
    let mut jobs = jobs(&set, opts.sweep_points)?;
    jobs.extend(experiment_jobs()?);
    let order: Vec<String> = jobs.iter().map(|j| j.id.clone()).collect();
    // Longest first: the Euler runs (2e6 steps each) start before the adaptive ones, and
    // the robot runs (60 s, thousands of events at large beta) before the other adaptive ones.
    jobs.sort_by_key(|j| {
        (
            j.method != Integrator::Euler,
            !matches!(j.group, Group::Experiment | Group::WrappedTarget),
        )
    });
    progress.begin(steps(jobs.len()));
    progress.message(&format!("simulating {} runs", jobs.len()));
    let t_sim = Instant::now();
    let (done, compared) = rayon::join(
        || {
            jobs.into_par_iter()
                .map(|j| {
                    let r = execute(j);
                    progress.advance(1);
                    r
                })
                .collect::<Result<Vec<Done>>>()
        },
        || {
            against::CASES
                .par_iter()
                .map(|c| {
                    let r = against::run_case(*c);
                    progress.advance(1);
                    r
                })
                .collect::<Result<Vec<_>>>()
        },
    );
    let (mut done, against) = (done?, compared?);
    let sim_seconds = t_sim.elapsed().as_secs_f64();
    done.sort_by_key(|d| order.iter().position(|id| *id == d.job.id));
    let res = Results {
        set,
        done,
        sweep_points: opts.sweep_points,
        sim_seconds,
        against,
    };

    progress.message("writing results and figures");
    let out = &opts.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // The experiment's outputs (each with an animation, the slowest files to draw) are
    // written beside the simulation section's.
    let (simulation, experiment) = rayon::join(
        || -> Result<_> {
            let n_runs = write_run_folders(out, &res)?;
            let scenario_files = write_scenario_files(out, &res)?;
            let figs = report::figures(&res)?;
            let svgs: Vec<(String, String)> = figs
                .par_iter()
                .map(|(stem, fig)| {
                    let files = auxlayer_plot::save(fig, &out.join(stem))
                        .with_context(|| format!("drawing {stem}"))?;
                    progress.advance(1);
                    let svg = std::fs::read_to_string(&files[1])
                        .with_context(|| format!("reading back {}", files[1].display()))?;
                    Ok((stem.clone(), svg))
                })
                .collect::<Result<_>>()?;
            let tables = report::write_tables(out, &res)?;
            Ok((figs.len(), n_runs, scenario_files, svgs, tables))
        },
        || write_experiment(out, &res, progress),
    );
    let (n_figs, n_runs, scenario_files, svgs, tables) = simulation?;
    let experiment = experiment?;
    let total = started.elapsed().as_secs_f64();
    report::write_html(
        out,
        &res,
        &svgs,
        &experiment,
        &scenario_files,
        &tables,
        total,
    )?;
    progress.advance(1);
    let overview = report::overview(&res);
    let verdict = report::verdict(&res, &tables.claims);
    let numbers_only = res.group(Group::WrappedTarget).len();
    Ok(Reproduction {
        overview,
        verdict,
        figures: n_figs,
        scenario_files: scenario_files.len(),
        run_folders: n_runs,
        experiment_folders: experiment.len(),
        numbers_only,
        seconds: total,
        claims: tables.claims,
        results: res,
    })
}

/// `runs/<id>/` with trajectory.csv, events.csv, summary.json and scenario.toml for every
/// run of the simulation section except the sweep (whose numbers are in sweep.csv).
/// Returns the number of folders.
fn write_run_folders(out: &Path, res: &Results) -> Result<usize> {
    let runs: Vec<&Done> = res
        .done
        .iter()
        .filter(|d| matches!(d.job.group, Group::Main | Group::Static))
        .collect();
    runs.par_iter().try_for_each(|d| {
        let dir = out.join("runs").join(&d.job.id);
        output::write_run(&dir, &d.sc, &d.run, &d.summary)
            .with_context(|| format!("writing {}", dir.display()))?;
        Ok::<_, Error>(())
    })?;
    Ok(runs.len())
}

/// `experiment/<id>/` for each robot scenario: what `auxlayer run` writes for it
/// (trajectory.csv, events.csv, summary.json, scenario.toml and the robot outputs: plane
/// view, angular positions, robots.gif, robots.csv), and the same for the attacked run
/// with the wrapped target without figures. Returns the figures of each robot scenario as
/// inline SVG, in the order of [`paper::EXPERIMENT`].
fn write_experiment(
    out: &Path,
    res: &Results,
    progress: &dyn Progress,
) -> Result<Vec<report::ExperimentSvgs>> {
    let dir = out.join("experiment");
    let wrapped = res.group(Group::WrappedTarget);
    wrapped.par_iter().try_for_each(|d| {
        let dir = dir.join(&d.job.id);
        output::write_run(&dir, &d.sc, &d.run, &d.summary)
            .with_context(|| format!("writing {}", dir.display()))?;
        Ok::<_, Error>(())
    })?;
    res.experiment()
        .par_iter()
        .map(|d| {
            let dir = dir.join(&d.job.id);
            output::write_run(&dir, &d.sc, &d.run, &d.summary)
                .with_context(|| format!("writing {}", dir.display()))?;
            let (files, figures) = rayon::join(
                || robots::write_robot_outputs(&d.sc, &d.run, &dir),
                || robots::robot_figures_svg(&d.sc, &d.run),
            );
            files.with_context(|| format!("writing the robot outputs in {}", dir.display()))?;
            let figures = figures.with_context(|| format!("drawing {}", d.job.id))?;
            progress.advance(1);
            Ok(report::ExperimentSvgs {
                id: d.job.id.clone(),
                figures,
            })
        })
        .collect()
}

/// Writes the scenario files used into `scenarios/` (Euler versions; the adaptive ones
/// differ only in `solver.method`) and returns (file name, what it reproduces).
fn write_scenario_files(out: &Path, res: &Results) -> Result<Vec<(String, String)>> {
    let dir = out.join("scenarios");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut list = Vec::new();
    let mut put = |name: &str, f: &ScenarioFile, what: &str, extra: &str| -> Result<()> {
        let header = format!(
            "{what}\nWritten by `auxlayer reproduce` from {}.\nRun alone: auxlayer run {}/{name} -o results/{stem}{extra}\n(add --set solver.method=adaptive for the adaptive integrator).",
            res.set.origin,
            dir.display(),
            stem = name.trim_end_matches(".toml")
        );
        let path = dir.join(name);
        std::fs::write(&path, paper::scenario_text(f, &header)?)
            .with_context(|| format!("writing {}", path.display()))?;
        list.push((name.to_string(), what.to_string()));
        Ok(())
    };
    for (k, name) in NAMES.iter().enumerate() {
        let what = if k == 0 {
            "Figure 1 (no auxiliary layer) and the beta = 0 curve of Figure 3.".to_string()
        } else {
            format!(
                "Figure {f} (beta = {b}), Table I's column beta = {b}, Figures 3, 4 and 7.",
                f = report::beta_figure(k - 1),
                b = BETAS[k - 1]
            )
        };
        put(
            &format!("{name}.toml"),
            &res.get(&format!("{name}-euler")).job.file,
            &what,
            "",
        )?;
    }
    for b in BETAS {
        put(
            &format!("static-beta{b}.toml"),
            &res.get(&format!("static-beta{b}-euler")).job.file,
            &format!(
                "Figure 6 and the static-trigger table: the static (state-based) trigger at beta = {b}."
            ),
            "",
        )?;
    }
    let sweep = res.sweep();
    let last = sweep.last().expect("sweep");
    // Named for the sweep, not for its last point: it reruns any beta.
    let mut file = last.job.file.clone();
    file.name = Some("sweep".into());
    put(
        "sweep.toml",
        &file,
        "Figure 5 (trade-off): one point of the sweep over beta (adaptive integrator).",
        " --set auxiliary.beta=BETA\n(beta > 0; the sweep's beta = 0 point is beta0.toml with the adaptive integrator)",
    )?;
    // The robot scenarios are copied as shipped (their comments explain the choices).
    for (k, (name, text)) in paper::EXPERIMENT.iter().enumerate() {
        let stem = name.trim_end_matches(".toml");
        let d = res.get(stem);
        let what = format!(
            "The experiment in simulation {}: beta = {}{}. Outputs in experiment/{stem}/.",
            [
                "without attack",
                "under attack",
                "with a large beta (actuator saturation)"
            ][k],
            d.job.beta,
            figures::attack_target(&d.sc).map_or(", no attack".into(), |t| format!(
                ", offset attack x_ad = {t}"
            ))
        );
        write_copy(
            &dir,
            name,
            &[
                &what,
                &format!(
                    "Written by `auxlayer reproduce`: a copy of the built-in scenarios/{name}."
                ),
                &format!(
                    "Run alone: auxlayer run {}/{name} -o results/{stem}",
                    dir.display()
                ),
            ],
            text,
        )?;
        list.push((name.to_string(), what));
    }
    // So are the scenarios of the section "Against W-MSR", for `auxlayer compare`.
    list.extend(write_compare_scenarios(&dir)?);
    if let Some(c) = &res.set.calibration {
        let p = dir.join("calibration.json");
        std::fs::write(&p, serde_json::to_string_pretty(c)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
        list.push((
            "calibration.json".into(),
            "The calibration that produced the paper scenarios.".into(),
        ));
    }
    Ok(list)
}

/// Copies the scenarios of the section "Against W-MSR" ([`against::CASES`]) into `dir`
/// under their file names, each with a header saying where it comes from and how to run
/// it; returns (file name, what it reproduces).
pub fn write_compare_scenarios(dir: &Path) -> Result<Vec<(String, String)>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut list = Vec::new();
    for case in &against::CASES {
        let name = Path::new(case.path)
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or(case.path);
        let stem = name.trim_end_matches(".toml");
        let what = format!(
            "Figure 8 and the table of the section \"Against W-MSR\": {stem} under every protocol."
        );
        write_copy(
            dir,
            name,
            &[
                &what,
                &format!(
                    "Written by `auxlayer reproduce`: a copy of the built-in {}.",
                    case.path
                ),
                &format!(
                    "Run alone: auxlayer compare {}/{name} -o results/compare-{stem}",
                    dir.display()
                ),
            ],
            case.text,
        )?;
        list.push((name.to_string(), what));
    }
    Ok(list)
}

/// Writes `dir/name`: a shipped scenario's `text` as it is, under a header of comment
/// lines saying what it reproduces, where it comes from and how to run it.
fn write_copy(dir: &Path, name: &str, header: &[&str], text: &str) -> Result<()> {
    let mut s = String::new();
    for line in header {
        s.push_str("# ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str("#\n");
    s.push_str(text);
    let path = dir.join(name);
    std::fs::write(&path, s).with_context(|| format!("writing {}", path.display()))
}

//! `auxlayer reproduce`: the paper's simulation section in one command. Runs every
//! scenario (Table I's gains, no auxiliary layer, the static trigger, a sweep over beta)
//! with the paper's Euler and with the adaptive integrator in parallel, and the paper's
//! experiment (three robots on circles) in simulation, then writes the figures, the
//! tables, the design checks, the scenario files, the experiment's outputs and
//! `report.html`.

use crate::calibrate::Calibration;
use crate::error::{bail, Context, Error, Result};
use crate::paper::{self, Integrator, PaperParams, BETAS};
use crate::{against, figures, report, robots, Progress};
use auxlayer::metrics::{summarize, Summary};
use auxlayer::scenario::{self, ScenarioFile, StaticTrigger, TriggerFile};
use auxlayer::sim::Run;
use auxlayer::{output, simulate, Scenario};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a run is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Group {
    /// No auxiliary layer and Table I's gains, dynamic trigger.
    Main,
    /// The static trigger on Table I's scenarios.
    Static,
    /// The trade-off sweep over beta.
    Sweep,
    /// The paper's experiment in simulation: the robot scenarios of [`paper::EXPERIMENT`].
    Experiment,
    /// The attacked experiment with the attacker's target read modulo 2 pi
    /// ([`paper::WRAPPED_ATTACK_TARGET`]); only its numbers are reported.
    WrappedTarget,
}

/// One simulation to do.
#[derive(Debug, Clone)]
pub struct Job {
    /// Identifier, also the folder of its results: e.g. `beta2.5-euler`.
    pub id: String,
    /// The scenario file it came from (without the integrator), e.g. `beta2.5`.
    pub scenario: String,
    /// What it is for.
    pub group: Group,
    /// Inter-layer gain.
    pub beta: f64,
    /// Integrator.
    pub method: Integrator,
    /// The scenario.
    pub file: ScenarioFile,
}

/// A finished simulation.
pub struct Done {
    /// The job.
    pub job: Job,
    /// The validated scenario.
    pub sc: Scenario,
    /// The run.
    pub run: Run,
    /// Its summary.
    pub summary: Summary,
    /// Wall time of the simulation, seconds.
    pub seconds: f64,
}

/// The paper scenarios in use.
pub struct PaperSet {
    /// Where they came from (for the report).
    pub origin: String,
    /// beta0, beta1, beta2.5, beta5.
    pub files: [ScenarioFile; 4],
    /// The parameters read back from them.
    pub params: PaperParams,
    /// The calibration that produced them, when available.
    pub calibration: Option<Calibration>,
    /// The best calibration with one set of c1, c2, c3 for all gains, when available.
    pub shared: Option<Calibration>,
}

/// File names of the four paper scenarios.
pub const NAMES: [&str; 4] = ["beta0", "beta1", "beta2.5", "beta5"];

fn parse(text: &str, origin: &Path) -> Result<ScenarioFile> {
    let f = scenario::parse_file(text, origin, &[])?;
    paper::validate(&f)?;
    Ok(f)
}

/// Loads the paper scenarios from a folder, or the built-in copies of `scenarios/paper/`.
pub fn load_paper_set(dir: Option<&Path>) -> Result<PaperSet> {
    let mut files = Vec::new();
    let (mut cal_text, mut shared_text) = (None, None);
    match dir {
        Some(d) => {
            for n in NAMES {
                let p = d.join(format!("{n}.toml"));
                let text = std::fs::read_to_string(&p)
                    .with_context(|| format!("reading the paper scenario {}", p.display()))?;
                files.push(parse(&text, &p)?);
            }
            cal_text = std::fs::read_to_string(d.join("calibration.json")).ok();
            shared_text = std::fs::read_to_string(d.join("calibration-shared.json")).ok();
        }
        None => {
            for n in NAMES {
                let (_, text) = paper::SHIPPED
                    .iter()
                    .find(|(f, _)| *f == format!("{n}.toml"))
                    .expect("shipped scenario");
                files.push(parse(
                    text,
                    &PathBuf::from(format!("scenarios/paper/{n}.toml")),
                )?);
            }
            for (f, text) in paper::SHIPPED {
                match f {
                    "calibration.json" => cal_text = Some(text.to_string()),
                    "calibration-shared.json" => shared_text = Some(text.to_string()),
                    _ => {}
                }
            }
        }
    }
    let files: [ScenarioFile; 4] = files.try_into().expect("four files");
    if files[0].auxiliary.beta != 0.0 {
        bail!(
            "beta0.toml must have auxiliary.beta = 0, found {}",
            files[0].auxiliary.beta
        );
    }
    let params = paper::params_from_files(&files)?;
    let parse_cal = |t: Option<String>, what: &str| -> Result<Option<Calibration>> {
        t.map(|t| serde_json::from_str(&t).with_context(|| format!("reading {what}")))
            .transpose()
    };
    Ok(PaperSet {
        origin: dir.map_or("the built-in copy of scenarios/paper/".into(), |d| {
            d.display().to_string()
        }),
        files,
        params,
        calibration: parse_cal(cal_text, "calibration.json")?,
        shared: parse_cal(shared_text, "calibration-shared.json")?,
    })
}

/// The static trigger [event2] on a dynamic-trigger scenario: the same `c1, c2, c3`,
/// `eps` as stated, `kappa` = [`paper::STATIC_KAPPA`] and the `Dbar` for which
/// `eps - ||P_x||^2 Dbar^2 / c3` equals the dynamic trigger's `Omega`.
pub fn static_from(dynamic: &ScenarioFile, px_norm: f64) -> Result<ScenarioFile> {
    let TriggerFile::Dynamic(d) = &dynamic.trigger else {
        bail!("the static variant needs a dynamic-trigger scenario");
    };
    let eps = d.eps.unwrap_or(paper::EPS);
    let omega = d.omega.context("the paper scenario gives omega")?;
    let mut f = dynamic.clone();
    f.name = Some(format!("paper-static-beta{}", dynamic.auxiliary.beta));
    f.trigger = TriggerFile::Static(StaticTrigger {
        c1: d.c1,
        c2: d.c2,
        c3: d.c3,
        kappa: paper::STATIC_KAPPA,
        eps,
        attack_bound: ((eps - omega).max(0.0) * d.c3 / (px_norm * px_norm)).sqrt(),
        norm: d.norm,
    });
    Ok(f)
}

/// The beta values of the sweep.
pub fn sweep_betas(points: usize) -> Vec<f64> {
    (0..points)
        .map(|k| 6.0 * k as f64 / (points - 1) as f64)
        .map(|b| (b * 1e9).round() / 1e9)
        .collect()
}

/// The sweep's scenario at `beta`: Table I's beta = 5 scenario (its `c1, c2, c3` satisfy
/// the constraints for every beta up to 5) with beta changed, the adaptive integrator,
/// and continuous coupling at beta = 0 (no inter-layer link).
pub fn sweep_file(beta5: &ScenarioFile, beta: f64) -> ScenarioFile {
    let mut f = paper::with_integrator(beta5.clone(), Integrator::Adaptive);
    f.name = Some(format!("sweep-beta{beta}"));
    f.auxiliary.beta = beta;
    if beta == 0.0 {
        f.trigger = TriggerFile::Continuous;
    }
    f
}

/// Every job of `reproduce`.
pub fn jobs(set: &PaperSet, sweep_points: usize) -> Result<Vec<Job>> {
    let px = paper::validate(&set.files[1])?.norms.px;
    let mut out = Vec::new();
    for method in [Integrator::Euler, Integrator::Adaptive] {
        for (k, name) in NAMES.iter().enumerate() {
            out.push(Job {
                id: format!("{name}-{}", method.name()),
                scenario: name.to_string(),
                group: Group::Main,
                beta: set.files[k].auxiliary.beta,
                method,
                file: paper::with_integrator(set.files[k].clone(), method),
            });
        }
        for (k, beta) in BETAS.iter().enumerate() {
            let f = static_from(&set.files[k + 1], px)?;
            out.push(Job {
                id: format!("static-beta{beta}-{}", method.name()),
                scenario: format!("static-beta{beta}"),
                group: Group::Static,
                beta: *beta,
                method,
                file: paper::with_integrator(f, method),
            });
        }
    }
    for beta in sweep_betas(sweep_points) {
        out.push(Job {
            id: format!("sweep-beta{beta}"),
            scenario: "sweep".into(),
            group: Group::Sweep,
            beta,
            method: Integrator::Adaptive,
            file: sweep_file(&set.files[3], beta),
        });
    }
    Ok(out)
}

/// Id of the attacked experiment with the target read modulo 2 pi.
pub const WRAPPED_ID: &str = "paper-robots-attack-wrapped-target";

/// The experiment's jobs: the three robot scenarios (id = file stem) and the attacked one
/// with the target read modulo 2 pi.
pub fn experiment_jobs() -> Result<Vec<Job>> {
    let mut out = Vec::new();
    let mut add = |file: &str, text: &str, overrides: &[String], id: &str, group: Group| {
        let origin = PathBuf::from(format!("scenarios/{file}"));
        let mut f = scenario::parse_file(text, &origin, overrides)
            .with_context(|| format!("the built-in {}", origin.display()))?;
        if group == Group::WrappedTarget {
            f.name = Some(id.to_string());
        }
        let method = if f.solver.method == Integrator::Euler.name() {
            Integrator::Euler
        } else {
            Integrator::Adaptive
        };
        out.push(Job {
            id: id.to_string(),
            scenario: file.trim_end_matches(".toml").to_string(),
            group,
            beta: f.auxiliary.beta,
            method,
            file: f,
        });
        Ok::<_, Error>(())
    };
    for (file, text) in paper::EXPERIMENT {
        add(
            file,
            text,
            &[],
            file.trim_end_matches(".toml"),
            Group::Experiment,
        )?;
    }
    let (file, text) = paper::EXPERIMENT[1];
    add(
        file,
        text,
        &[format!("attack.target={}", paper::WRAPPED_ATTACK_TARGET)],
        WRAPPED_ID,
        Group::WrappedTarget,
    )?;
    Ok(out)
}

/// Runs one job.
pub fn execute(job: Job) -> Result<Done> {
    let name = job.id.clone();
    let sc =
        Scenario::from_file(job.file.clone(), &name).with_context(|| format!("scenario {name}"))?;
    let t = Instant::now();
    let run = simulate(&sc);
    let seconds = t.elapsed().as_secs_f64();
    let summary = summarize(&sc, &run);
    Ok(Done {
        job,
        sc,
        run,
        summary,
        seconds,
    })
}

/// The equilibrium of the offset attack with continuous coupling:
/// `(I - beta^2 K H^-1 G) x* = x_ad 1 - beta^2 K H^-1 D x0`
/// (for the mirror design `x* = (I - beta^2 A)^-1 (x_ad 1 + beta^2 b x0)`).
pub fn steady_state(sc: &Scenario, beta: f64) -> Option<Vec<f64>> {
    let target = figures::attack_target(sc)?;
    let d = &sc.design;
    let n = sc.agents();
    let h_inv = d.h.clone().try_inverse()?;
    let m = &d.k * &h_inv;
    let lhs = DMatrix::<f64>::identity(n, n) - (&m * &d.g) * (beta * beta);
    let rhs = DVector::from_element(n, target) - (&m * &d.d) * (beta * beta * sc.leader);
    lhs.lu().solve(&rhs).map(|v| v.iter().copied().collect())
}

/// Everything the outputs are made of.
pub struct Results {
    /// The paper scenarios.
    pub set: PaperSet,
    /// Finished runs, in job order.
    pub done: Vec<Done>,
    /// Sweep points.
    pub sweep_points: usize,
    /// Wall time of all simulations, seconds.
    pub sim_seconds: f64,
    /// The scenarios of the section "Against W-MSR" under every protocol.
    pub against: Vec<against::Compared>,
}

impl Results {
    /// The run with this id.
    pub fn get(&self, id: &str) -> &Done {
        self.done
            .iter()
            .find(|d| d.job.id == id)
            .unwrap_or_else(|| panic!("no run {id}"))
    }

    /// The sweep's runs in beta order.
    pub fn sweep(&self) -> Vec<&Done> {
        self.group(Group::Sweep)
    }

    /// The experiment's robot scenarios, in the order of [`paper::EXPERIMENT`].
    pub fn experiment(&self) -> Vec<&Done> {
        self.group(Group::Experiment)
    }

    /// The runs of a group, in job order.
    pub fn group(&self, g: Group) -> Vec<&Done> {
        self.done.iter().filter(|d| d.job.group == g).collect()
    }
}

/// What `reproduce` is asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output directory.
    pub out: PathBuf,
    /// Number of beta values in the trade-off sweep over [0, 6] (at least 2).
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
    if opts.sweep_points < 2 {
        bail!(
            "--sweep-points must be at least 2 (got {})",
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
                "Figure 2 for beta = {b}, Table I's column beta = {b}, Figures 3, 4 and 7.",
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
    put(
        "sweep.toml",
        &last.job.file,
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
        let mut s = String::new();
        for line in [
            what.as_str(),
            &format!("Written by `auxlayer reproduce`: a copy of the built-in scenarios/{name}."),
            &format!(
                "Run alone: auxlayer run {}/{name} -o results/{stem}",
                dir.display()
            ),
        ] {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
        s.push_str("#\n");
        s.push_str(text);
        let path = dir.join(name);
        std::fs::write(&path, s).with_context(|| format!("writing {}", path.display()))?;
        list.push((name.to_string(), what));
    }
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

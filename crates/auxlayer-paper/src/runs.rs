//! The runs of `reproduce`: the paper scenarios in use, the jobs planned from them (Table
//! I's gains with both integrators, no auxiliary layer, the static trigger, the sweep over
//! beta, the experiment's robot scenarios), running a job, and the results the outputs
//! are made of.

use crate::against;
use crate::calibrate::Calibration;
use crate::error::{bail, Context, Error, Result};
use crate::figures;
use crate::paper::{self, Integrator, PaperParams, BETAS};
use auxlayer::metrics::{summarize, Summary};
use auxlayer::scenario::{self, ScenarioFile, StaticTrigger, TriggerFile};
use auxlayer::sim::Run;
use auxlayer::{simulate, Scenario};
use nalgebra::{DMatrix, DVector};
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

/// The static trigger `[event2]` on a dynamic-trigger scenario: the same `c1, c2, c3`,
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

//! What every experiment kind shares: thread pools, progress bars and the run record.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::any::Any;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Options from the command line.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub scale: crate::Scale,
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Replaces the experiment file's seed.
    pub seed: Option<u64>,
    /// Replaces the experiment file's number of realisations (`[experiment] seeds`).
    pub seeds: Option<usize>,
    /// Output directory (default `results/<name>`).
    pub out: Option<PathBuf>,
    /// Show progress bars (they also hide themselves when stderr is not a terminal).
    pub progress: bool,
    /// Run only the cases with these labels (`None`: every case).
    pub cases: Option<Vec<String>>,
    /// Runs already made in this process (shared by `repro all`).
    pub cache: RunCache,
    /// Continue long runs from their last checkpoint (kinds that write checkpoints), or
    /// keep the rows an earlier run left in the output directory (Table 3).
    pub resume: bool,
    /// With `resume`: also read back finished rows from these directories (partial runs
    /// of the same file, scale and seed made elsewhere, e.g. on another machine).
    pub merge_from: Vec<PathBuf>,
    /// The planet disc: stop each case at the first block end at or after this time (years),
    /// with a checkpoint that `--resume` continues (`--stop-at-years`).
    pub stop_at_years: Option<f64>,
}

impl RunOptions {
    /// Where an experiment writes: `--out`, or `results/<name>` under the project root.
    pub fn output_dir(&self, root: &Path, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| root.join("results").join(name))
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            scale: crate::Scale::Paper,
            threads: None,
            seed: None,
            seeds: None,
            out: None,
            progress: true,
            cases: None,
            cache: Default::default(),
            resume: false,
            merge_from: Vec::new(),
            stop_at_years: None,
        }
    }
}

/// Results of runs already made in this process, keyed by everything that determines them
/// (each kind makes its keys), so that `repro all` never runs the same simulation twice
/// (Table 3 reuses Table 2's runs). Values of any type; a kind reads back its own.
#[derive(Clone, Default)]
pub struct RunCache(Arc<Mutex<HashMap<String, Arc<dyn Any + Send + Sync>>>>);

impl std::fmt::Debug for RunCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.0.lock().map(|m| m.len()).unwrap_or(0);
        write!(f, "RunCache({n} runs)")
    }
}

impl RunCache {
    /// The run filed under `key`, if there is one of type `T`.
    pub fn get<T: Clone + 'static>(&self, key: &str) -> anyhow::Result<Option<T>> {
        let map = self
            .0
            .lock()
            .map_err(|_| anyhow::anyhow!("run cache poisoned"))?;
        Ok(map.get(key).and_then(|v| v.downcast_ref::<T>()).cloned())
    }

    /// Files `value` under `key`.
    pub fn insert<T: Send + Sync + 'static>(&self, key: String, value: T) -> anyhow::Result<()> {
        self.0
            .lock()
            .map_err(|_| anyhow::anyhow!("run cache poisoned"))?
            .insert(key, Arc::new(value));
        Ok(())
    }
}

static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Asks running experiments to stop at their next block boundary (from a Ctrl-C handler);
/// kinds with checkpoints write one first.
pub fn request_stop() {
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Withdraws a stop request, for a process that runs again after a stop (tests do).
pub fn clear_stop() {
    STOP.store(false, std::sync::atomic::Ordering::SeqCst);
}

/// True once [`request_stop`] was called.
pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::SeqCst)
}

/// A run that Ctrl-C ([`request_stop`]) ended before its end: the text says what was
/// written and how to continue. `cargo xtask` exits with status 130 on it.
#[derive(Debug, thiserror::Error)]
#[error("stopped by Ctrl-C: {0}")]
pub struct Stopped(pub String);

/// `Err(Stopped(what()))` once a stop was requested; called where the state is consistent
/// by kinds that keep nothing of an unfinished run.
pub fn stop_point(what: impl FnOnce() -> String) -> Result<(), Stopped> {
    if stop_requested() {
        Err(Stopped(what()))
    } else {
        Ok(())
    }
}

/// Keeps the cases that `only` names (all when `None`), by label or, for a realisation of an
/// ensemble, by the label of its case (which selects every realisation). When several
/// experiments are run together, a label may belong to another file; it is an error
/// (listing the file's labels) only when no case of this file is selected. `names` reads a
/// case's label and its case's label (each kind has its own case type).
pub fn select_cases<C>(
    cases: &mut Vec<C>,
    names: fn(&C) -> [&str; 2],
    only: &Option<Vec<String>>,
    file: &Path,
) -> anyhow::Result<()> {
    let Some(only) = only else {
        return Ok(());
    };
    let known: Vec<String> = cases.iter().map(|c| names(c)[0].to_owned()).collect();
    cases.retain(|c| only.iter().any(|l| names(c).contains(&l.as_str())));
    if cases.is_empty() {
        anyhow::bail!(
            "{}: no case labelled {}; the cases are: {}",
            file.display(),
            only.iter()
                .map(|l| format!("`{l}`"))
                .collect::<Vec<_>>()
                .join(", "),
            known.join(" | ")
        );
    }
    Ok(())
}

/// A set of progress bars, one per case.
pub struct Progress {
    multi: MultiProgress,
    enabled: bool,
}

impl Progress {
    pub fn new(enabled: bool) -> Self {
        let multi = MultiProgress::with_draw_target(if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        });
        Self { multi, enabled }
    }

    /// A bar counting simulated years for one case.
    pub fn bar(&self, label: &str, years: u64) -> ProgressBar {
        if !self.enabled {
            return ProgressBar::hidden();
        }
        let bar = self.multi.add(ProgressBar::new(years));
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>22} [{bar:30}] {pos:>4}/{len} yr  {msg}  ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(label.to_owned());
        bar
    }
}

/// Runs `f` on a rayon pool of `threads` threads (all cores if `None`).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> anyhow::Result<T> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    Ok(pool.install(f))
}

/// The commit the running code was built from (HEAD when it was compiled; a build from
/// uncommitted changes names their parent). Read at build time, so a run that lasts while
/// HEAD moves still names its own code.
pub fn git_commit() -> &'static str {
    env!("SPH_AV_BUILD_COMMIT")
}

/// What `run.toml` records about a run.
#[derive(Debug, Serialize, Deserialize)]
pub struct RunRecord {
    pub experiment: String,
    pub file: String,
    pub scale: crate::Scale,
    pub seed: u64,
    /// Realisations of each case (seeds drawn from `seed`); 1 when absent.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub seeds: usize,
    pub threads: usize,
    pub git_commit: String,
    /// Wall time of this invocation.
    pub total_wall_seconds: f64,
    /// Cases read back from an earlier run in the same directory (`--resume`), not run by
    /// this invocation; their timings below are the earlier run's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed_cases: Vec<String>,
    /// Total wall time of the earlier invocations those cases come from.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub resumed_wall_seconds: f64,
    pub case: Vec<CaseTiming>,
    /// The experiment file exactly as read.
    pub experiment_file: String,
}

impl RunRecord {
    /// Writes the record as `out/run.toml`.
    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        std::fs::write(out.join("run.toml"), toml::to_string(self)?)?;
        Ok(())
    }
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Timing of one case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseTiming {
    pub label: String,
    pub wall_seconds: f64,
    pub substeps: u64,
    pub particle_updates: u64,
    /// Particle substeps of the point masses' pull (`sph_core::StepStats`; 0 without
    /// substeps).
    #[serde(default)]
    pub point_mass_substeps: u64,
    pub interactions: u64,
    pub particle_updates_per_second: f64,
    /// Wall seconds per engine phase: drift+predict, tree, density, neighbour lists,
    /// gradients, switch, forces.
    pub phase_seconds: [f64; 7],
    /// Particle steps set by each time-step criterion (`sph_core::StepCriteria`).
    #[serde(default)]
    pub step_criteria: sph_core::StepCriteria,
    /// The same as percentages of all particle steps.
    #[serde(default)]
    pub step_criteria_percent: CriterionPercent,
}

/// Each time-step criterion's share of the particle steps, in per cent (see
/// `sph_core::StepCriteria`; the first four add up to 100).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CriterionPercent {
    pub courant: f64,
    pub acceleration: f64,
    pub orbit_fraction: f64,
    pub dt_max: f64,
    pub held_by_level_limits: f64,
}

impl CriterionPercent {
    /// The shares of `c`'s counts.
    pub fn of(c: &sph_core::StepCriteria) -> Self {
        let pct = |n: u64| 100.0 * c.share(n);
        Self {
            courant: pct(c.courant),
            acceleration: pct(c.acceleration),
            orbit_fraction: pct(c.orbit_fraction),
            dt_max: pct(c.dt_max),
            held_by_level_limits: pct(c.held_by_level_limits),
        }
    }
}

/// One case's cost, in a [`CaseRecord`].
pub struct CaseCost {
    pub label: String,
    pub wall_seconds: f64,
    pub particle_updates: u64,
}

/// `run.toml` of a kind that runs its cases in one process and keeps nothing between runs
/// (the cross-code ring, the Keplerian ring, the viscosity calibration): the experiment, the
/// seed, threads, commit and scale, the total and each case's wall time and particle updates,
/// and the experiment file as read.
pub struct CaseRecord<'a> {
    pub name: &'a str,
    pub seed: u64,
    pub threads: usize,
    pub scale: crate::Scale,
    pub total_wall_seconds: f64,
    pub cases: Vec<CaseCost>,
    pub experiment_file: &'a str,
}

impl CaseRecord<'_> {
    /// Writes `<out>/run.toml`.
    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        let cases = &self.cases;
        let record = toml::toml! {
            experiment = (self.name)
            seed = (self.seed as i64)
            threads = (self.threads as i64)
            git_commit = (git_commit())
            scale = (self.scale.name())
            total_wall_seconds = (self.total_wall_seconds)
            case_labels = (cases.iter().map(|c| c.label.clone()).collect::<Vec<String>>())
            case_wall_seconds = (cases.iter().map(|c| c.wall_seconds).collect::<Vec<f64>>())
            case_particle_updates = (cases.iter().map(|c| c.particle_updates as i64).collect::<Vec<i64>>())
            experiment_file = (self.experiment_file)
        };
        std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
        Ok(())
    }
}

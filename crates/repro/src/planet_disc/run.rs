//! Running one case: its disc drawn, evolved with checkpoints and snapshots, resumed, stopped,
//! and measured at the end into a [`PlanetCaseResult`].

use super::numbers::{disc_profile, dissipation_at_end, numbers};
use super::{PlanetCase, PlanetExperiment, PlanetNumbers, record};
use crate::runner::{self};
use diagnostics::map::{Grid, surface_density_grid};
use diagnostics::profile::Profile;
use serde::{Deserialize, Serialize};
use sph_core::checkpoint::{CheckpointKey, engine_digest};
use sph_core::{Particles, Simulation, SimulationConfig, Vector, units};
use std::path::Path;

/// What one case measured. Its record ([`record`]) keeps everything but the particles,
/// which are empty in a result read back from one.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanetCaseResult {
    pub label: String,
    /// The file's case this is a realisation of, which realisation (0-based), and the seed
    /// of its initial disc.
    pub case_label: String,
    pub realisation: usize,
    pub seed: u64,
    pub alpha: f64,
    pub switch: String,
    pub ours: bool,
    #[serde(skip)]
    pub final_position: Vec<Vector<2>>,
    #[serde(skip)]
    pub final_velocity: Vec<Vector<2>>,
    #[serde(skip)]
    pub final_smoothing_length: Vec<f64>,
    #[serde(skip)]
    pub final_mass: Vec<f64>,
    #[serde(skip)]
    pub final_multiplier: Vec<f64>,
    /// Σ at the end on the experiment's map grid (`PlanetExperiment::map_grid`), from the
    /// particles; kept beside the record, not in it, and `None` in a result read back from
    /// a record that has no map.
    #[serde(skip)]
    pub sigma_map: Option<Grid>,
    #[serde(with = "record::xy")]
    pub planet_position: Vector<2>,
    /// Gap, wakes and AV multiplier at the end ([`numbers`]).
    pub numbers: PlanetNumbers,
    pub profile_start: Profile,
    pub profile_end: Profile,
    pub accreted_planet: f64,
    pub accreted_star: f64,
    pub accreted_particles: usize,
    /// Wall time of this process's part of the run (a resumed run counts from the resume).
    pub wall_seconds: f64,
    pub particle_updates: u64,
    pub substeps: u64,
    /// Particle updates and substeps since t = 0, across resumed runs.
    pub total_particle_updates: u64,
    pub total_substeps: u64,
    pub mean_active_fraction: f64,
    pub resumed_from_years: Option<f64>,
    /// Wall time per engine phase (drift+predict, tree, density, neighbour lists,
    /// gradients, switch, forces), seconds, since t = 0 across resumed runs (checkpoints
    /// carry it; one that did not leaves its part out).
    pub phase_seconds: [f64; 7],
    /// The particle updates since t = 0 that `phase_seconds` times.
    pub timed_updates: u64,
    /// Particle steps set by each time-step criterion since t = 0 (checkpoints carry them).
    pub step_criteria: sph_core::StepCriteria,
}

/// Every case of a run stopped where `--stop-at-years` asked: not a failure, and nothing
/// tabulated (the message lists each case's checkpoint).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct StoppedAt(pub String);

/// Why a case stopped before its end.
#[derive(Debug, thiserror::Error)]
#[error(
    "case `{label}` stopped at t = {years} yr; checkpoint written to {checkpoint}; continue with --resume"
)]
pub struct Interrupted {
    pub label: String,
    pub years: f64,
    pub checkpoint: String,
}

/// Where a run stops before the experiment's end, with a checkpoint, as Ctrl-C would.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StopAt {
    /// After this many blocks of this call (for tests).
    pub after_blocks: Option<usize>,
    /// At the first block end at or after this time, years since t = 0 (`--stop-at-years`).
    pub years: Option<f64>,
}

/// Runs (or resumes) one case. `stop_after_blocks` interrupts the run after that many blocks
/// of this call, as Ctrl-C would (for tests).
pub fn run_case(
    exp: &PlanetExperiment,
    case: &PlanetCase,
    seed: u64,
    out: &Path,
    resume: bool,
    stop_after_blocks: Option<usize>,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<PlanetCaseResult> {
    let stop = StopAt {
        after_blocks: stop_after_blocks,
        years: None,
    };
    run_realisation(exp, case, 0, seed, out, resume, stop, bar)
}

/// Realisation `realisation` of `file_case` as [`run_realisation`] runs it: its label, the
/// seed of its disc, its engine configuration, the fingerprint of its parameters and the
/// digest of the engine's arithmetic (its checkpoints' key), and its checkpoint's path
/// under `out`.
struct Realisation {
    case: PlanetCase,
    seed: u64,
    config: SimulationConfig,
    fingerprint: String,
    code: u64,
    checkpoint: std::path::PathBuf,
}

impl Realisation {
    fn of(
        exp: &PlanetExperiment,
        file_case: &PlanetCase,
        realisation: usize,
        seed: u64,
        out: &Path,
    ) -> anyhow::Result<Self> {
        let n = exp.experiment.seeds.max(realisation + 1);
        let case = PlanetCase {
            label: crate::config::realisation_label(&file_case.label, realisation, n),
            ..file_case.clone()
        };
        let seed = crate::rng::realisation_seed(seed, realisation);
        let mut one = exp.clone();
        one.experiment.seeds = 1;
        let fingerprint = format!("{:?}|{:?}|{seed}", one, case);
        let checkpoint = out
            .join("checkpoints")
            .join(format!("{}.ckpt", crate::validate::file_label(&case.label)));
        let config = exp.engine_config(&case);
        let code = engine_digest::<2>(&config, case.switch.build::<2>(case.alpha)?)?;
        Ok(Self {
            case,
            seed,
            config,
            fingerprint,
            code,
            checkpoint,
        })
    }

    /// The key its checkpoints and record are written under: a checkpoint resumes only under
    /// the same parameters and the same engine arithmetic.
    fn key(&self) -> CheckpointKey<'_> {
        CheckpointKey {
            parameters: &self.fingerprint,
            code: self.code,
        }
    }
}

/// The simulation that realisation `realisation` of `file_case` left in its checkpoint under
/// `out` (`repro --stop-at-years`, or any checkpoint of an unfinished run): for measuring
/// the engine on a disc evolved for hundreds of years (`cargo xtask bench`).
pub fn resume_realisation(
    exp: &PlanetExperiment,
    file_case: &PlanetCase,
    realisation: usize,
    seed: u64,
    out: &Path,
) -> anyhow::Result<Simulation<2>> {
    let r = Realisation::of(exp, file_case, realisation, seed, out)?;
    let switch = r.case.switch.build::<2>(r.case.alpha)?;
    Ok(Simulation::resume(
        &r.checkpoint,
        &r.key(),
        exp.point_masses(),
        r.config.clone(),
        switch,
    )?)
}

/// Whether realisation `realisation` of `file_case`, resumed under `out`, would be taken
/// from a record that has no Σ map beside it: it has no checkpoint there and a record
/// written under its key (a record of another key is the error running it would give).
pub(super) fn record_without_map(
    exp: &PlanetExperiment,
    file_case: &PlanetCase,
    realisation: usize,
    seed: u64,
    out: &Path,
) -> anyhow::Result<bool> {
    let run = Realisation::of(exp, file_case, realisation, seed, out)?;
    let kept = record::path(out, &run.case.label);
    if run.checkpoint.exists() || !kept.exists() || record::map_path(&kept).exists() {
        return Ok(false);
    }
    // Read for its key alone (it has no map to read): the error running it would give.
    record::read(&kept, &run.key(), &exp.map_grid())?;
    Ok(true)
}

/// Runs (or resumes) realisation `realisation` (0-based) of a case: its disc is drawn from
/// [`crate::rng::realisation_seed`]`(seed, realisation)`, and with several realisations its
/// label, checkpoint and snapshots are `LABEL #k`'s. Realisation 0 of a one-realisation run is
/// the case itself, with the fingerprint its checkpoints always had; the fingerprint never
/// depends on how many realisations the ensemble has, so a realisation resumes in an
/// ensemble of any size.
#[allow(clippy::too_many_arguments)]
pub fn run_realisation(
    exp: &PlanetExperiment,
    file_case: &PlanetCase,
    realisation: usize,
    seed: u64,
    out: &Path,
    resume: bool,
    stop_at: StopAt,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<PlanetCaseResult> {
    let run = Realisation::of(exp, file_case, realisation, seed, out)?;
    let (case, seed, ckpt, key) = (&run.case, run.seed, &run.checkpoint, run.key());
    let snap_dir = out.join("snapshots");
    std::fs::create_dir_all(out.join("checkpoints"))?;
    std::fs::create_dir_all(&snap_dir)?;
    let profile_of = |x: &[Vector<2>], m: &[f64]| disc_profile(exp, x, m);
    let cfg = run.config.clone();
    let switch = case.switch.build::<2>(case.alpha)?;
    // A finished case whose particles are gone (a part run elsewhere, or another day) is
    // taken from its record.
    let record_path = record::path(out, &case.label);
    if resume && !ckpt.exists() && record_path.exists() {
        bar.finish();
        return record::read(&record_path, &key, &exp.map_grid());
    }
    let (pos, vel, mass) = crate::ic::power_law_disc(&exp.disc, seed);
    let profile_start = profile_of(&pos, &mass);
    let masses = exp.point_masses();
    let (mut sim, resumed_from_years) = if resume && ckpt.exists() {
        let sim = Simulation::resume(ckpt, &key, masses, cfg, switch)?;
        let t = units::code_to_years(sim.time());
        (sim, Some(t))
    } else {
        let h0 = crate::ic::disc_initial_h(&exp.disc, exp.numerics.neighbours);
        (
            Simulation::new(Particles::new(pos, vel, mass, h0)?, masses, cfg, switch)?,
            None,
        )
    };
    let dt = exp.numerics.sample_interval_years;
    let blocks = (exp.physics.duration_years / dt).round() as usize;
    let done = (units::code_to_years(sim.time()) / dt).round() as usize;
    let every = |years: f64| ((years / dt).round() as usize).max(1);
    let (ck_every, snap_every) = (
        every(exp.output.checkpoint_interval_years),
        every(exp.output.snapshot_interval_years),
    );
    let start = std::time::Instant::now();
    let (updates0, substeps0) = (sim.stats().particle_updates, sim.stats().substeps);
    let mut active_fraction_sum = 0.0;
    let mut this_call = 0usize;
    bar.set_position((done as f64 * dt) as u64);
    for b in done + 1..=blocks {
        let before = sim.stats();
        let n = sim.particles.len() as f64;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        let s = sim.stats();
        let sub = (s.substeps - before.substeps).max(1) as f64;
        active_fraction_sum += (s.particle_updates - before.particle_updates) as f64 / (sub * n);
        this_call += 1;
        if b % snap_every == 0 || b == blocks {
            crate::snapshot::ParticleSnapshot::of(&sim).write(&snap_dir.join(format!(
                "{}_t{:06.1}yr.parquet",
                crate::validate::file_label(&case.label),
                b as f64 * dt
            )))?;
        }
        let stop = runner::stop_requested()
            || stop_at.after_blocks == Some(this_call)
            || stop_at
                .years
                .is_some_and(|y| b as f64 * dt >= y - 1e-9 * dt);
        if b % ck_every == 0 || b == blocks || stop {
            sim.write_checkpoint(ckpt, &key)?;
        }
        bar.set_position((b as f64 * dt) as u64);
        if stop && b < blocks {
            return Err(Interrupted {
                label: case.label.clone(),
                years: b as f64 * dt,
                checkpoint: ckpt.display().to_string(),
            }
            .into());
        }
    }
    bar.finish();
    let planet_position = sim.point_mass_positions()[1];
    let p = &sim.particles;
    let acc = sim.accreted();
    let profile_end = profile_of(&p.position, &p.mass);
    let mut result = PlanetCaseResult {
        label: case.label.clone(),
        case_label: file_case.label.clone(),
        realisation,
        seed,
        alpha: case.alpha,
        switch: case.switch.label().to_owned(),
        ours: case.ours,
        numbers: numbers(exp, &profile_start, &profile_end, p, planet_position),
        profile_start,
        profile_end,
        final_position: p.position.clone(),
        final_velocity: p.velocity.clone(),
        final_smoothing_length: p.smoothing_length.clone(),
        final_mass: p.mass.clone(),
        final_multiplier: p.av_multiplier.clone(),
        sigma_map: Some(surface_density_grid(
            exp.numerics.kernel,
            &p.position,
            &p.mass,
            &p.smoothing_length,
            exp.map_grid(),
        )),
        planet_position,
        accreted_star: acc[0].mass,
        accreted_planet: acc[1].mass,
        accreted_particles: acc[0].particles + acc[1].particles,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_updates: sim.stats().particle_updates - updates0,
        substeps: sim.stats().substeps - substeps0,
        total_particle_updates: sim.stats().particle_updates,
        total_substeps: sim.stats().substeps,
        mean_active_fraction: active_fraction_sum / this_call.max(1) as f64,
        resumed_from_years,
        phase_seconds: sim.stats().phase_seconds.as_array(),
        timed_updates: sim.stats().particle_updates - sim.stats().untimed_updates,
        step_criteria: sim.stats().step_criteria,
    };
    (
        result.numbers.dissipation_away,
        result.numbers.dissipation_wake,
    ) = dissipation_at_end(exp, &mut sim, planet_position)?;
    record::write(&record_path, &key, &result)?;
    Ok(result)
}

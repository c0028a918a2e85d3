//! A planet in the disc (Sect. 7, Fig. 5), kind `planet_disc`.
//!
//! An isothermal power-law disc around a fixed star, with a planet on a prescribed circular
//! orbit (Plummer-softened, accreting gas within a fraction of its Hill radius), evolved with
//! pressure and AV under each case's switch. Long runs write a checkpoint at a fixed cadence
//! and can be resumed bit-identically (`--resume`); Ctrl-C stops at the next block with a
//! checkpoint written. Particle snapshots go to Parquet (not committed). At the end: Σ maps,
//! Σ(R) profiles and the numbers of the gap, the wakes, the AV multiplier and accretion.
//! Each finished case also leaves its [`record`], the result without the particles, from
//! which a later run takes the case when its checkpoint is gone.

use crate::config::{ConfigError, DiscSetup, Meta, Numerics, Scale, validate_gas};
use crate::runner::{self, Progress, RunOptions};
use crate::validate::Checker;
use anyhow::Context;
use diagnostics::dissipation::{DissipationSplit, dissipation_split};
use diagnostics::map::{Grid, interpolate_points, surface_density_grid};
use diagnostics::profile::{Profile, surface_density};
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::checkpoint::{CheckpointKey, engine_digest};
use sph_core::gravity::{Motion, PointMass};
use sph_core::{Particles, Simulation, SimulationConfig, Vector, units};
use std::path::Path;
use switches::SwitchConfig;

pub mod record;

/// `[planet]`.
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planet {
    /// Jupiter masses.
    pub mass_jupiter: f64,
    /// Orbital radius (au).
    pub orbit_radius: f64,
    /// Plummer softening in Hill radii R_H = a (M_p / 3 M_*)^(1/3).
    pub softening_hill: f64,
    /// Gas within this many Hill radii of the planet is accreted.
    pub accretion_hill: f64,
    /// How the planet and the star move (default: a prescribed circle about a fixed star).
    #[serde(default)]
    pub motion: PlanetMotion,
}

/// As `#[derive(Debug)]` would print it, but without `motion` while it is the default: the
/// checkpoint fingerprint is the experiment's Debug text, and checkpoints written before the
/// field existed (runs of circular orbits) must stay valid.
impl std::fmt::Debug for Planet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Planet");
        d.field("mass_jupiter", &self.mass_jupiter)
            .field("orbit_radius", &self.orbit_radius)
            .field("softening_hill", &self.softening_hill)
            .field("accretion_hill", &self.accretion_hill);
        if self.motion != PlanetMotion::Circular {
            d.field("motion", &self.motion);
        }
        d.finish()
    }
}

/// `[planet] motion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanetMotion {
    /// The star fixed at the origin, the planet on a prescribed circular orbit.
    #[default]
    Circular,
    /// Star and planet integrated as bodies, started on their circular two-body orbit about
    /// the barycentre at the origin; both feel the gas (the disc's pull and the indirect
    /// term are then in the dynamics) and take the mass and momentum they accrete.
    Integrated,
}

/// `[physics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetPhysics {
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub beta: f64,
    pub duration_years: f64,
}

/// `[output]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetOutput {
    pub checkpoint_interval_years: f64,
    pub snapshot_interval_years: f64,
    /// Cells per side of the Σ map over [−extent, extent]².
    pub map_cells: usize,
    pub map_extent: f64,
    /// Radial bins of Σ(R).
    pub profile_bins: usize,
    /// Radii (au) along which the wake contrast max Σ(φ)/mean Σ(φ) is measured.
    pub wake_radii: Vec<f64>,
}

/// One `[[case]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetCase {
    pub label: String,
    pub alpha: f64,
    pub switch: SwitchConfig,
    #[serde(default)]
    pub ours: bool,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetCi {
    pub particles: Option<usize>,
    pub duration_years: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetScales {
    pub ci: PlanetCi,
}

/// An experiment of kind `planet_disc`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetExperiment {
    pub experiment: Meta,
    pub disc: DiscSetup,
    pub planet: Planet,
    pub physics: PlanetPhysics,
    pub numerics: Numerics,
    pub output: PlanetOutput,
    #[serde(rename = "case")]
    pub cases: Vec<PlanetCase>,
    #[serde(default)]
    pub scale: PlanetScales,
}

impl PlanetExperiment {
    /// Parses and validates the file's text, at the paper's scale and at the CI scale.
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        crate::validate::parse_validated(text, file)
    }

    /// Checks every value against its allowed range.
    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, true)?;
        self.disc.validate(c)?;
        let p = &self.planet;
        c.real(
            "planet.mass_jupiter",
            p.mass_jupiter,
            p.mass_jupiter > 0.0 && p.mass_jupiter < 100.0,
            "(0, 100)",
        )?;
        c.real(
            "planet.orbit_radius",
            p.orbit_radius,
            p.orbit_radius > self.disc.accretion_radius && p.orbit_radius <= 1e5,
            "(disc.accretion_radius, 1e5] au",
        )?;
        c.within("planet.softening_hill", p.softening_hill, 0.0, 2.0)?;
        c.within("planet.accretion_hill", p.accretion_hill, 0.0, 1.0)?;
        let ph = &self.physics;
        validate_gas(c, "physics", ph.temperature, ph.mean_molecular_weight)?;
        c.within("physics.beta", ph.beta, 0.0, 20.0)?;
        c.duration("physics.duration_years", ph.duration_years)?;
        self.numerics.validate(c, ph.duration_years)?;
        let o = &self.output;
        let dt = self.numerics.sample_interval_years;
        for (key, v) in [
            (
                "output.checkpoint_interval_years",
                o.checkpoint_interval_years,
            ),
            ("output.snapshot_interval_years", o.snapshot_interval_years),
        ] {
            c.multiple_of(key, v, dt, "numerics.sample_interval_years")?;
        }
        c.count("output.map_cells", o.map_cells, 16, 4096)?;
        c.positive_up_to("output.map_extent", o.map_extent, 1e5)?;
        c.count("output.profile_bins", o.profile_bins, 1, 100_000)?;
        // The maps must reach the disc and resolve its width, or they come out empty at the
        // end of the run; a wake circle outside the disc has no gas to compare (its
        // contrast would be 0/0).
        let d = &self.disc;
        c.real(
            "output.map_extent",
            o.map_extent,
            o.map_extent > d.inner_radius,
            &format!(
                "(disc.inner_radius = {} au, 1e5] au, to reach the disc",
                d.inner_radius
            ),
        )?;
        let widest = (d.outer_radius - d.inner_radius) / 4.0;
        c.real(
            "output.map_cells",
            o.map_cells as f64,
            2.0 * o.map_extent / o.map_cells as f64 <= widest,
            &format!(
                "at least {} for output.map_extent = {} au (cells no wider than a quarter of the disc's width, {widest} au)",
                (2.0 * o.map_extent / widest).ceil(),
                o.map_extent
            ),
        )?;
        c.each(
            "output.wake_radii",
            &o.wake_radii,
            |r| r >= d.inner_radius && r <= d.outer_radius && r <= o.map_extent,
            &format!(
                "each in [disc.inner_radius, disc.outer_radius] = [{}, {}] au and ≤ output.map_extent",
                d.inner_radius, d.outer_radius
            ),
        )?;
        c.count("output.wake_radii (length)", o.wake_radii.len(), 0, 100)?;
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        for (k, case) in self.cases.iter().enumerate() {
            c.within(&format!("case[{k}].alpha"), case.alpha, 0.0, 10.0)?;
            c.switch(&format!("case[{k}].switch"), &case.switch)?;
        }
        if let Some(n) = self.scale.ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(y) = self.scale.ci.duration_years {
            c.duration("scale.ci.duration_years", y)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        if scale == Scale::Ci {
            e.disc.particles = self.scale.ci.particles.unwrap_or(e.disc.particles);
            e.physics.duration_years = self
                .scale
                .ci
                .duration_years
                .unwrap_or(e.physics.duration_years);
        }
        e
    }

    /// Planet mass (M_sun) and Hill radius (au).
    pub fn planet_mass_and_hill_radius(&self) -> (f64, f64) {
        let m = self.planet.mass_jupiter * units::MJUP_MSUN;
        let hill = self.planet.orbit_radius * (m / (3.0 * self.disc.star_mass)).cbrt();
        (m, hill)
    }

    /// The star and the planet, the planet starting on the +x axis on the circular orbit of
    /// separation a, Ω = sqrt(G (M_* + M_p)/a³). `Circular`: the star fixed (the indirect
    /// term of the planet's pull on it is neglected), the planet's orbit prescribed.
    /// `Integrated`: both bodies, at −M_p/(M_*+M_p) a and +M_*/(M_*+M_p) a with the
    /// matching velocities Ω times those, so that the barycentre is at rest at the origin.
    pub fn point_masses(&self) -> Vec<PointMass> {
        let (m, hill) = self.planet_mass_and_hill_radius();
        let m_star = self.disc.star_mass;
        let a = self.planet.orbit_radius;
        let omega = (units::G * (m_star + m) / a.powi(3)).sqrt();
        let star = PointMass::star(m_star).with_accretion_radius(self.disc.accretion_radius);
        let planet = PointMass {
            mass: m,
            softening: self.planet.softening_hill * hill,
            motion: Motion::Circular {
                radius: a,
                angular_velocity: omega,
                phase: 0.0,
            },
            accretion_radius: self.planet.accretion_hill * hill,
        };
        match self.planet.motion {
            PlanetMotion::Circular => vec![star, planet],
            PlanetMotion::Integrated => {
                let body = |x: f64| Motion::Integrated {
                    position: [x, 0.0, 0.0],
                    velocity: [0.0, omega * x, 0.0],
                    feels_gas: true,
                };
                let total = m_star + m;
                vec![
                    PointMass {
                        motion: body(-m / total * a),
                        ..star
                    },
                    PointMass {
                        motion: body(m_star / total * a),
                        ..planet
                    },
                ]
            }
        }
    }

    /// The engine's configuration for one case (also used by `cargo xtask bench`).
    pub fn engine_config(&self, case: &PlanetCase) -> SimulationConfig {
        let p = &self.physics;
        self.numerics.engine_config(
            true,
            sph_core::eos::SoundSpeed::isothermal(p.temperature, p.mean_molecular_weight),
            case.alpha,
            p.beta,
            false,
        )
    }
}

impl crate::validate::Validate for PlanetExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}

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
    let profile_of = |x: &[Vector<2>], m: &[f64]| {
        let pad = 0.2 * (exp.disc.outer_radius - exp.disc.inner_radius);
        surface_density(
            x,
            m,
            (exp.disc.inner_radius - pad).max(0.0),
            exp.disc.outer_radius + pad,
            exp.output.profile_bins,
        )
    };
    let cfg = run.config.clone();
    let switch = case.switch.build::<2>(case.alpha)?;
    // A finished case whose particles are gone (a part run elsewhere, or another day) is
    // taken from its record.
    let record_path = record::path(out, &case.label);
    if resume && !ckpt.exists() && record_path.exists() {
        bar.finish();
        return record::read(&record_path, &key);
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

/// The numbers of one case (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanetNumbers {
    /// Σ(R_p)/Σ₀(R_p), azimuthally averaged in the bin holding the planet's radius.
    pub gap_depth: f64,
    /// Radial extent (au) of the gap about R_p: the troughs with Σ/Σ₀ < 1/2 that begin
    /// within 2 R_H of the orbit on either side, and the co-orbital bins between them
    /// (0 if there is no trough; see `gap_width`).
    pub gap_width: f64,
    /// max_φ Σ / mean_φ Σ along each wake radius.
    pub wake_contrast: Vec<f64>,
    /// Mean AV multiplier away from the planet and in its wake (see [`numbers`]).
    pub multiplier_away: f64,
    pub multiplier_wake: f64,
    /// AV dissipation by term away from the planet and in its wake, at the end (the state
    /// refreshed: see [`dissipation_at_end`]); zero in a record written before it was
    /// measured.
    #[serde(default)]
    pub dissipation_away: DissipationSplit,
    #[serde(default)]
    pub dissipation_wake: DissipationSplit,
    /// The gap as planet-disc papers measure it ([`diagnostics::gap`]) on the same Σ/Σ₀:
    /// troughs searched within 5 R_H of the orbit; `None` in a record written before it
    /// was measured.
    #[serde(default)]
    pub gap: Option<diagnostics::gap::Gap>,
    /// Mean smoothing length (au) of the particles in the radial bin of the orbit, outside
    /// 2 R_H of the planet (the resolution at which the gap is resolved); 0 in a record
    /// written before it was measured.
    #[serde(default)]
    pub smoothing_length_at_orbit: f64,
    /// Σ (M_sun/au²) on `profile_end`'s bins without the gas within 2 R_H of the planet:
    /// over `profile_start` it is the Σ/Σ₀ the gap numbers are measured on; empty in a
    /// record written before it was kept.
    #[serde(default)]
    pub sigma_without_planet: Vec<f64>,
}

/// Where a particle at `x` is, for the numbers: away from the planet at `planet` (more than
/// 3 au from it and 2 au from its orbit of radius `a` in radius), in its wake (within 3 au,
/// outside `inner`, 2 R_H), or neither.
fn region(x: &Vector<2>, planet: &Vector<2>, a: f64, inner: f64) -> Option<Region> {
    let d = (x - planet).norm();
    if d > 3.0 && (x.norm() - a).abs() > 2.0 {
        Some(Region::Away)
    } else if d <= 3.0 && d > inner {
        Some(Region::Wake)
    } else {
        None
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Away,
    Wake,
}

/// The AV dissipation split by term ([`diagnostics::dissipation`]) away from the planet and
/// in its wake, on the state of `sim` recomputed in place ([`Simulation::refresh`]: the
/// neighbour lists a resumed run lacks, so that a case resumed at its end measures what the
/// uninterrupted one does). Call it after everything else is read off the final state.
pub fn dissipation_at_end(
    exp: &PlanetExperiment,
    sim: &mut Simulation<2>,
    planet: Vector<2>,
) -> anyhow::Result<(DissipationSplit, DissipationSplit)> {
    sim.refresh()?;
    let heating = sim.viscous_heating();
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let a = exp.planet.orbit_radius;
    let p = &sim.particles;
    let within = |wanted: Region| {
        dissipation_split(&p.mass, &heating, |i| {
            region(&p.position[i], &planet, a, 2.0 * hill) == Some(wanted)
        })
    };
    Ok((within(Region::Away), within(Region::Wake)))
}

/// Σ(R) on `edges` without the gas within `radius` of `centre`, each annulus's area
/// reduced by the part of that disc inside it (counted on a 200 × 200 grid over the disc):
/// the azimuthal average of the disc itself, without the gas bound to the planet, which
/// would read as a spike at the planet's radius where the gap is. Also returns the
/// particles counted in each bin.
fn sigma_without(
    edges: &[f64],
    position: &[Vector<2>],
    mass: &[f64],
    centre: &Vector<2>,
    radius: f64,
) -> (Vec<f64>, Vec<u64>) {
    let bins = edges.len() - 1;
    let bin_of = |r: f64| edges.windows(2).position(|w| w[0] <= r && r < w[1]);
    let mut m = vec![0.0; bins];
    let mut count = vec![0u64; bins];
    for (x, &mi) in position.iter().zip(mass) {
        if (x - centre).norm() > radius
            && let Some(k) = bin_of(x.norm())
        {
            m[k] += mi;
            count[k] += 1;
        }
    }
    let cells = 200;
    let side = 2.0 * radius / cells as f64;
    let mut cut = vec![0.0; bins];
    for a in 0..cells {
        for b in 0..cells {
            let offset = Vector::<2>::new(
                -radius + (a as f64 + 0.5) * side,
                -radius + (b as f64 + 0.5) * side,
            );
            if offset.norm() <= radius
                && let Some(k) = bin_of((centre + offset).norm())
            {
                cut[k] += side * side;
            }
        }
    }
    let sigma = (0..bins)
        .map(|k| {
            let area = std::f64::consts::PI * (edges[k + 1].powi(2) - edges[k].powi(2));
            m[k] / (area - cut[k]).max(1e-300)
        })
        .collect();
    (sigma, count)
}

/// Gap, wakes and AV multiplier of a case. The gap is measured on Σ(R) without the gas
/// within 2 R_H of the planet (see `sigma_without`). "Away": particles more than 3 au from
/// the planet and more than 2 au from its orbit in radius; "wake": particles within 3 au
/// of the planet but outside 2 R_H.
/// `start` and `end` are Σ(R) at t = 0 and now, `p` the particles now and `planet` the
/// planet's position.
pub fn numbers(
    exp: &PlanetExperiment,
    start: &Profile,
    end: &Profile,
    p: &Particles<2>,
    planet: Vector<2>,
) -> PlanetNumbers {
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let a = exp.planet.orbit_radius;
    let (sigma_disc, counts) = sigma_without(&end.edges, &p.position, &p.mass, &planet, 2.0 * hill);
    let ratio: Vec<f64> = sigma_disc
        .iter()
        .zip(&start.sigma)
        .map(|(&s, &s0)| if s0 > 0.0 { s / s0 } else { f64::NAN })
        .collect();
    let k_p = end
        .edges
        .windows(2)
        .position(|w| w[0] <= a && a < w[1])
        .unwrap_or(0);
    let gap_depth = ratio[k_p];
    let gap = diagnostics::gap::measure(&end.edges, &ratio, &counts, a, 5.0 * hill, 2.0 * hill);
    let gap_width = gap.width_half_sigma0;
    let (lo, hi) = (end.edges[k_p], end.edges[k_p + 1]);
    let at_orbit: Vec<f64> = (0..p.len())
        .filter(|&i| {
            let r = p.position[i].norm();
            lo <= r && r < hi && (p.position[i] - planet).norm() > 2.0 * hill
        })
        .map(|i| p.smoothing_length[i])
        .collect();
    let smoothing_length_at_orbit = at_orbit.iter().sum::<f64>() / at_orbit.len().max(1) as f64;
    let phi_samples = 720;
    let wake_contrast = exp
        .output
        .wake_radii
        .iter()
        .map(|&radius| {
            let pts: Vec<(f64, f64)> = (0..phi_samples)
                .map(|k| {
                    let phi = 2.0 * std::f64::consts::PI * k as f64 / phi_samples as f64;
                    (radius * phi.cos(), radius * phi.sin())
                })
                .collect();
            let s = interpolate_points(
                exp.numerics.kernel,
                &p.position,
                &p.mass,
                &p.smoothing_length,
                &pts,
            );
            let mean = s.iter().sum::<f64>() / s.len() as f64;
            s.iter().copied().fold(0.0, f64::max) / mean
        })
        .collect();
    let (mut away, mut n_away, mut wake, mut n_wake) = (0.0, 0usize, 0.0, 0usize);
    for (x, &f) in p.position.iter().zip(&p.av_multiplier) {
        match region(x, &planet, a, 2.0 * hill) {
            Some(Region::Away) => {
                away += f;
                n_away += 1;
            }
            Some(Region::Wake) => {
                wake += f;
                n_wake += 1;
            }
            None => {}
        }
    }
    PlanetNumbers {
        gap_depth,
        gap_width,
        wake_contrast,
        multiplier_away: away / n_away.max(1) as f64,
        multiplier_wake: wake / n_wake.max(1) as f64,
        dissipation_away: DissipationSplit::default(),
        dissipation_wake: DissipationSplit::default(),
        gap: Some(gap),
        smoothing_length_at_orbit,
        sigma_without_planet: sigma_disc,
    }
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The grid averaged over blocks of `k` × `k` cells (edge blocks over what they hold).
fn coarsen(g: &Grid, k: usize) -> Grid {
    if k <= 1 {
        return g.clone();
    }
    let (nx, ny) = (g.nx.div_ceil(k), g.ny.div_ceil(k));
    let mut value = vec![0.0; nx * ny];
    let mut count = vec![0usize; nx * ny];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let c = (iy / k) * nx + ix / k;
            value[c] += g.value[iy * g.nx + ix];
            count[c] += 1;
        }
    }
    value
        .iter_mut()
        .zip(&count)
        .for_each(|(v, &c)| *v /= c.max(1) as f64);
    Grid {
        x: g.x,
        y: g.y,
        nx,
        ny,
        value,
    }
}

/// A colour for log10 Σ between `lo` and `hi` (dark blue → yellow).
fn colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    let stops = [
        (0.0, (13.0, 8.0, 135.0)),
        (0.25, (126.0, 3.0, 168.0)),
        (0.5, (204.0, 71.0, 120.0)),
        (0.75, (248.0, 149.0, 64.0)),
        (1.0, (240.0, 249.0, 33.0)),
    ];
    let k = stops
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let (t0, c0) = stops[k];
    let (t1, c1) = stops[k + 1];
    let u = (t - t0) / (t1 - t0);
    let mix = |a: f64, b: f64| (a + u * (b - a)).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

fn maps_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    maps: &[(String, Grid, Vector<2>)],
    range: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (panels, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 130);
    for (panel, (title, grid, planet)) in panels.split_evenly((1, maps.len())).iter().zip(maps) {
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(grid.x[0]..grid.x[1], grid.y[0]..grid.y[1])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (au)")
            .y_desc("y (au)")
            .label_style(("sans-serif", 12))
            .draw()?;
        let (dx, dy) = (
            (grid.x[1] - grid.x[0]) / grid.nx as f64,
            (grid.y[1] - grid.y[0]) / grid.ny as f64,
        );
        chart.draw_series((0..grid.ny).flat_map(|iy| {
            (0..grid.nx).map(move |ix| {
                let v = grid.value[iy * grid.nx + ix];
                let l = if v > 0.0 { v.log10() } else { range.0 };
                let (x0, y0) = (grid.x[0] + ix as f64 * dx, grid.y[0] + iy as f64 * dy);
                Rectangle::new(
                    [(x0, y0), (x0 + dx, y0 + dy)],
                    colour(l, range.0, range.1).filled(),
                )
            })
        }))?;
        chart.draw_series(std::iter::once(Circle::new(
            (planet[0], planet[1]),
            6,
            WHITE.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Cross::new(
            (0.0, 0.0),
            5,
            WHITE.stroke_width(2),
        )))?;
    }
    // Colour bar: log10 Σ in M_sun/au².
    let mut cb = ChartBuilder::on(&bar)
        .margin(10)
        .margin_top(40)
        .y_label_area_size(60)
        .caption("log Σ", ("sans-serif", 14))
        .build_cartesian_2d(0.0..1.0, range.0..range.1)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| format!("{v:.1}"))
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = range.0 + (range.1 - range.0) * k as f64 / steps as f64;
        let b = range.0 + (range.1 - range.0) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour(0.5 * (a + b), range.0, range.1).filled(),
        )
    }))?;
    area.present()?;
    Ok(())
}

fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    results: &[PlanetCaseResult],
    a: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let first = &results[0];
    let (x0, x1) = (
        first.profile_start.edges[0],
        *first.profile_start.edges.last().unwrap_or(&1.0),
    );
    let y_max = results
        .iter()
        .flat_map(|r| r.profile_end.sigma.iter().chain(&r.profile_start.sigma))
        .fold(0.0_f64, |m, &v| m.max(v));
    let mut chart = ChartBuilder::on(&area)
        .caption("Azimuthally averaged surface density", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, 0.0..y_max * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("R (au)")
        .y_desc("Σ (M_sun/au²)")
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    let line = |p: &Profile| -> Vec<(f64, f64)> {
        p.centres()
            .into_iter()
            .zip(p.sigma.iter().copied())
            .collect()
    };
    chart
        .draw_series(DashedLineSeries::new(
            line(&first.profile_start),
            6,
            4,
            BLACK.stroke_width(1),
        ))?
        .label("initial")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
    ];
    for (k, r) in results.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(LineSeries::new(line(&r.profile_end), c.stroke_width(2)))?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(a, 0.0), (a, y_max)],
        BLACK.mix(0.4).stroke_width(1),
    )))?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    area.present()?;
    Ok(())
}

/// The markdown table of the run.
pub fn markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult], scale: Scale) -> String {
    let (m, hill) = exp.planet_mass_and_hill_radius();
    let mut s = format!(
        "# Figure 5: a {} M_J planet at {} au ({} particles, {} yr, scale `{}`)\n\n\
         Hill radius {:.3} au; softening {} R_H, accretion radius {} R_H; planet mass {:.3e} M_sun.\n\n",
        exp.planet.mass_jupiter,
        exp.planet.orbit_radius,
        exp.disc.particles,
        exp.physics.duration_years,
        match scale {
            Scale::Ci => "ci",
            Scale::Paper => "paper",
        },
        hill,
        exp.planet.softening_hill,
        exp.planet.accretion_hill,
        m
    );
    s.push_str("| case | gap depth Σ/Σ₀ at R_p | gap width (au, Σ/Σ₀ < 1/2) |");
    for r in &exp.output.wake_radii {
        s.push_str(&format!(" wake max/mean at {r} au |"));
    }
    s.push_str(" mean f away | mean f in wake | accreted by planet (M_sun) | by star | particles accreted | updates/s | mean active fraction | engine time (s) |\n|---|---|---|");
    for _ in &exp.output.wake_radii {
        s.push_str("---|");
    }
    s.push_str("---|---|---|---|---|---|---|---|\n");
    for r in results {
        let n = &r.numbers;
        s.push_str(&format!(
            "| {}{} | {:.3} | {:.2} |",
            r.label,
            if r.ours { " (ours)" } else { "" },
            n.gap_depth,
            n.gap_width
        ));
        for c in &n.wake_contrast {
            s.push_str(&format!(" {c:.3} |"));
        }
        // The engine's time since t = 0 over every resumed part of the case, and its rate; the
        // active fraction of the blocks this process ran ("—" where it ran none).
        let engine_seconds: f64 = r.phase_seconds.iter().sum();
        let rate = if r.timed_updates == 0 {
            "— | ".to_owned()
        } else {
            format!(
                "{:.3e} | ",
                r.timed_updates as f64 / engine_seconds.max(1e-9)
            )
        };
        let fraction = if r.particle_updates == 0 {
            "—".to_owned()
        } else {
            format!("{:.3}", r.mean_active_fraction)
        };
        let timing = if r.timed_updates == 0 {
            format!("{rate}{fraction} | —")
        } else {
            format!("{rate}{fraction} | {engine_seconds:.0}")
        };
        s.push_str(&format!(
            " {:.3} | {:.3} | {:.3e} | {:.3e} | {} | {timing}{} |\n",
            n.multiplier_away,
            n.multiplier_wake,
            r.accreted_planet,
            r.accreted_star,
            r.accreted_particles,
            r.resumed_from_years
                .map(|t| format!(" (resumed at {} yr)", resume_years(t)))
                .unwrap_or_default()
        ));
    }
    s.push_str(&gap_markdown(exp, results));
    s.push_str(&dissipation_markdown(results));
    s.push_str(&ensemble_markdown(exp, results));
    s.push_str("\nGap depth: Σ/Σ₀ in the radial bin of the planet's orbit (azimuthal average without the gas within 2 R_H of the planet, which is bound to it; Σ₀ the initial profile); gap width: from the inner edge of the trough inside the orbit to the outer edge of the trough outside it (troughs: runs of bins with Σ/Σ₀ < 1/2 that begin within 2 R_H of the orbit; the co-orbital bins between them count as gap whatever their Σ). Wake contrast: the largest over the mean Σ along a circle. Mean f: the AV multiplier of particles more than 3 au from the planet and 2 au from its orbit (away), and within 3 au of the planet outside 2 R_H (wake). Engine time: the seconds the engine spent stepping the case since t = 0, summed over the runs that resumed it (a part resumed from a checkpoint that kept no timings is left out, and updates/s is over the timed updates); mean active fraction: of the blocks this process ran.\n");
    s
}

/// The aspect ratio H/R = c/(Ω R) of the isothermal disc at the planet's orbit, Ω the
/// Keplerian angular velocity about the star.
pub fn aspect_ratio_at_orbit(exp: &PlanetExperiment) -> f64 {
    let c =
        units::isothermal_sound_speed(exp.physics.temperature, exp.physics.mean_molecular_weight);
    let a = exp.planet.orbit_radius;
    c / (exp.disc.star_mass / a).sqrt()
}

/// The gap as planet-disc papers measure it ([`diagnostics::gap`]), one row per case.
fn gap_markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult]) -> String {
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let h_over_r = aspect_ratio_at_orbit(exp);
    let mut s = format!(
        "\n## The gap's troughs (at the end)\n\nH/R = {h_over_r:.4} at the orbit (H = {:.3} au); troughs searched within 5 R_H = {:.2} au of the orbit.\n\n| case | inner trough Σ/Σ₀ | at R (au) | particles in its bin | outer trough Σ/Σ₀ | at R (au) | particles in its bin | gap floor (lower trough) | width Σ/Σ₀ < 1/2 (au) | width at half depth (au) | h at R_p (au) | h/H at R_p |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        h_over_r * exp.planet.orbit_radius,
        5.0 * hill
    );
    let trough = |t: Option<diagnostics::gap::Trough>| match t {
        Some(t) => format!("{:.3} | {:.2} | {}", t.minimum, t.radius, t.particles),
        None => "— | — | —".to_owned(),
    };
    for r in results {
        let n = &r.numbers;
        let Some(g) = n.gap else {
            s.push_str(&format!(
                "| {} | not in this record (tabulate from the final checkpoint) |||||||||||\n",
                r.label
            ));
            continue;
        };
        let h = n.smoothing_length_at_orbit;
        s.push_str(&format!(
            "| {}{} | {} | {} | {} | {:.2} | {:.2} | {:.3} | {:.3} |\n",
            r.label,
            if r.ours { " (ours)" } else { "" },
            trough(g.inner),
            trough(g.outer),
            g.depth().map_or("—".to_owned(), |d| format!("{d:.3}")),
            g.width_half_sigma0,
            g.width_half_depth,
            h,
            h / (h_over_r * exp.planet.orbit_radius),
        ));
    }
    s.push_str("\nTroughs: the lowest bin of Σ/Σ₀ (the same azimuthal average as the gap depth, without the gas within 2 R_H of the planet) inside and outside the orbit's bin; the gap floor is the lower of the two, the depth planet-disc papers quote (Kanagawa et al. 2015), where Σ/Σ₀ at R_p is the co-orbital region's. Width at half depth: where Σ/Σ₀ < (1 + floor)/2, counted as the gap width is. Particles: how many sample the trough's bin (its Σ/Σ₀ is uncertain by about one over their square root). h at R_p: the mean smoothing length in the orbit's bin outside 2 R_H.\n");
    s
}

/// Which AV term dissipates, away from the planet and in its wake, at the end.
fn dissipation_markdown(results: &[PlanetCaseResult]) -> String {
    let mut s = String::from(
        "\n## Which AV term dissipates (at the end)\n\n\
         Σ m_i du_i/dt of the linear term α c̄ μ and of the quadratic term β μ², as the run's \
         form scales them (Eq. 2: both by the switch; `α only`: the linear one alone); \
         share: the quadratic term's; unswitched/run: the dissipation with β μ² at full \
         strength on the same pairs over the run's (1 where the switch leaves β alone). \
         Code units (M_sun au² per code time³).\n\n\
         | case | away: linear | away: quadratic | away: share | away: unswitched/run | wake: linear | wake: quadratic | wake: share | wake: unswitched/run |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let cells = |d: &DissipationSplit| {
        format!(
            "{:.3e} | {:.3e} | {:.3} | {:.3}",
            d.linear,
            d.quadratic,
            d.quadratic_share(),
            d.unswitched_over_switched()
        )
    };
    for r in results {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            r.label,
            cells(&r.numbers.dissipation_away),
            cells(&r.numbers.dissipation_wake)
        ));
    }
    s
}

/// A checkpoint's time for a reader: the time is a sum of steps, so a checkpoint
/// written at 212 yr holds 211.99999999999997; rounded to a microyear it prints as 212.
fn resume_years(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

/// A case's result as a member of an ensemble.
impl crate::ensemble::Realised for PlanetCaseResult {
    fn case_label(&self) -> &str {
        &self.case_label
    }
    fn realisation(&self) -> usize {
        self.realisation
    }
    fn is_row(&self, row: &crate::paper::Row) -> bool {
        !self.ours && self.switch == row.switch && (self.alpha - row.alpha).abs() < 1e-9
    }
}

/// With several realisations: each case's numbers as mean ± standard error, and the paper's
/// ordering of B and NK judged on the paired differences of the wake contrasts. Nothing for
/// one realisation.
/// A trough's minimum, radius and particles, NaN where the record has none.
fn trough_of(
    r: &PlanetCaseResult,
    side: impl Fn(&diagnostics::gap::Gap) -> Option<diagnostics::gap::Trough>,
) -> (f64, f64, f64) {
    r.numbers
        .gap
        .as_ref()
        .and_then(side)
        .map_or((f64::NAN, f64::NAN, f64::NAN), |t| {
            (t.minimum, t.radius, t.particles as f64)
        })
}

/// The gap floor ([`diagnostics::gap::Gap::depth`]), NaN where the record has none.
pub fn gap_floor(r: &PlanetCaseResult) -> f64 {
    r.numbers.gap.and_then(|g| g.depth()).unwrap_or(f64::NAN)
}

/// The gap's width at half depth, NaN where the record has none.
pub fn width_half_depth(r: &PlanetCaseResult) -> f64 {
    r.numbers.gap.map_or(f64::NAN, |g| g.width_half_depth)
}

fn ensemble_markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult]) -> String {
    use crate::ensemble::{Measure, by_case, cell, orderings_markdown, values};
    let groups = by_case(results);
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    if n < 2 {
        return String::new();
    }
    let mut s = format!(
        "\n## Over {n} realisations (mean ± standard error)\n\n| case | gap depth | gap width (au) |"
    );
    for r in &exp.output.wake_radii {
        s.push_str(&format!(" wake max/mean at {r} au |"));
    }
    s.push_str(
        " gap floor | width at half depth (au) | mean f away | mean f in wake |\n|---|---|---|",
    );
    for _ in &exp.output.wake_radii {
        s.push_str("---|");
    }
    s.push_str("---|---|---|---|\n");
    let f3 = |v: f64| format!("{v:.3}");
    for g in &groups {
        s.push_str(&format!(
            "| {} | {} | {} |",
            g[0].case_label,
            cell(&values(g, |r: &PlanetCaseResult| r.numbers.gap_depth), f3),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.gap_width),
                |v| format!("{v:.2}")
            ),
        ));
        for k in 0..exp.output.wake_radii.len() {
            s.push_str(&format!(
                " {} |",
                cell(
                    &values(g, |r: &PlanetCaseResult| r.numbers.wake_contrast[k]),
                    f3
                )
            ));
        }
        s.push_str(&format!(
            " {} | {} | {} | {} |\n",
            cell(&values(g, gap_floor), f3),
            cell(&values(g, width_half_depth), |v| format!("{v:.2}")),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.multiplier_away),
                f3
            ),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.multiplier_wake),
                f3
            ),
        ));
    }
    let names: Vec<String> = exp
        .output
        .wake_radii
        .iter()
        .map(|r| format!("wake contrast at {r} au"))
        .collect();
    type Reader = Box<dyn Fn(&PlanetCaseResult) -> f64>;
    let readers: Vec<Reader> = (0..names.len())
        .map(|k| Box::new(move |r: &PlanetCaseResult| r.numbers.wake_contrast[k]) as Reader)
        .collect();
    let measures: Vec<Measure<PlanetCaseResult>> = names
        .iter()
        .zip(&readers)
        .map(|(name, read)| (name.as_str(), read.as_ref()))
        .collect();
    s.push_str(&orderings_markdown(
        results,
        crate::paper::FIG5_ORDERINGS,
        &measures,
        |v| format!("{v:.3}"),
    ));
    s
}

/// Runs a `planet_disc` file: every case (resuming from checkpoints with `--resume`), then
/// maps, profiles and the table.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<PlanetCaseResult>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let mut exp = PlanetExperiment::parse(&text, file)?.at_scale(opts.scale);
    if let Some(n) = opts.seeds {
        exp.experiment.seeds = n;
    }
    let n = exp.experiment.seeds;
    // `--case` picks the cases (or realisations, `LABEL #k`) to run; the experiment stays the
    // file's, all cases included, and so does each case's checkpoint fingerprint: a case
    // resumes whichever other cases ran beside it.
    let selected: Vec<(&PlanetCase, usize)> = exp
        .cases
        .iter()
        .flat_map(|c| (0..n).map(move |k| (c, k)))
        .filter(|(c, k)| {
            let label = crate::config::realisation_label(&c.label, *k, n);
            opts.cases
                .as_ref()
                .is_none_or(|only| only.iter().any(|l| *l == label || *l == c.label))
        })
        .collect();
    if selected.is_empty() {
        anyhow::bail!("{}: no case labelled {:?}", file.display(), opts.cases);
    }
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    // Parts run elsewhere bring their cases' checkpoints (final ones for finished cases) and
    // records, from which the cases are tabulated, or continued, as with --resume. A part
    // may come from another build: each checkpoint and record is keyed by the engine's
    // arithmetic and refused if it differs.
    for dir in &opts.merge_from {
        crate::merge::check_part_of(dir, file, opts.scale, seed)?;
        for sub in ["checkpoints", "snapshots", record::FOLDER] {
            if dir.join(sub).exists() {
                crate::merge::copy_tree(&dir.join(sub), &out.join(sub))?;
            }
        }
    }
    let resume = opts.resume || !opts.merge_from.is_empty();
    let progress = Progress::new(opts.progress);
    let start = std::time::Instant::now();
    let years = exp.physics.duration_years.round() as u64;
    // Cases one after another (each parallel over particles): an interrupted run then has
    // finished cases and at most one partial one.
    // A failure or a Ctrl-C ends the run; a stop at `--stop-at-years` goes on to the next case.
    let (results, threads) = runner::with_threads(opts.threads, || {
        let mut r: Vec<anyhow::Result<_>> = Vec::new();
        for &(c, k) in &selected {
            let label = crate::config::realisation_label(&c.label, k, n);
            let one = run_realisation(
                &exp,
                c,
                k,
                seed,
                &out,
                resume,
                StopAt {
                    after_blocks: None,
                    years: opts.stop_at_years,
                },
                &progress.bar(&label, years),
            );
            let go_on = match &one {
                Ok(_) => true,
                Err(e) => e.is::<Interrupted>() && !runner::stop_requested(),
            };
            r.push(one);
            if !go_on {
                break;
            }
        }
        (r, rayon::current_num_threads())
    })?;
    // `--stop-at-years` stops every case (a Ctrl-C stops the first and runs no other).
    if opts.stop_at_years.is_some() && !runner::stop_requested() {
        let mut stopped = Vec::new();
        for r in &results {
            match r {
                Err(e) => match e.downcast_ref::<Interrupted>() {
                    Some(i) => stopped.push(i.to_string()),
                    None => anyhow::bail!("{e:#}"),
                },
                Ok(r) => stopped.push(format!("case `{}` ran to its end", r.label)),
            }
        }
        return Err(StoppedAt(stopped.join("\n")).into());
    }
    let results = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
    let e = exp.output.map_extent;
    let cells = exp.output.map_cells;
    // Maps and profiles of the first realisation run of each case.
    let first: Vec<PlanetCaseResult> = results
        .iter()
        .filter(|r| {
            !results
                .iter()
                .any(|o| o.case_label == r.case_label && o.realisation < r.realisation)
        })
        .cloned()
        .collect();
    if let Some(r) = first.iter().find(|r| r.final_position.is_empty()) {
        anyhow::bail!(
            "{}: `{}` comes from its record ({}), which keeps no particles, and its Σ map needs \
             them: the first realisation of each case must run here, resume from its \
             checkpoint, or come with its checkpoint from a --merge part",
            file.display(),
            r.label,
            record::path(&out, &r.label).display()
        );
    }
    let maps: Vec<(String, Grid, Vector<2>)> = first
        .iter()
        .map(|r| {
            let grid = surface_density_grid(
                exp.numerics.kernel,
                &r.final_position,
                &r.final_mass,
                &r.final_smoothing_length,
                Grid {
                    x: [-e, e],
                    y: [-e, e],
                    nx: cells,
                    ny: cells,
                    value: Vec::new(),
                },
            );
            (
                format!("{}, t = {} yr", r.label, exp.physics.duration_years),
                grid,
                r.planet_position,
            )
        })
        .collect();
    let peak = maps
        .iter()
        .flat_map(|m| m.1.value.iter())
        .fold(0.0_f64, |a, &b| a.max(b));
    if !(peak > 0.0 && peak.is_finite()) {
        anyhow::bail!(
            "{}: the Σ maps hold no positive finite value (peak {peak}): nothing to draw",
            file.display()
        );
    }
    let range = (peak.log10() - 3.0, peak.log10());
    crate::plots::register_font();
    let stem = out.join(&exp.experiment.name);
    let width = 130 + 520 * maps.len() as u32;
    // The SVG draws every cell as a rectangle: coarsened to at most 100 × 100 cells a
    // panel to keep the file small (the PNG has the full grid).
    let coarse: Vec<(String, Grid, Vector<2>)> = maps
        .iter()
        .map(|(t, g, p)| (t.clone(), coarsen(g, g.nx.div_ceil(100)), *p))
        .collect();
    crate::plots::png_and_svg(&stem, (width, 560), &|a| maps_on(a, &maps, range), &|a| {
        maps_on(a, &coarse, range)
    })?;
    let a = exp.planet.orbit_radius;
    crate::plots::png_and_svg(
        &out.join("profiles"),
        (1000, 600),
        &|area| profiles_on(area, &first, a),
        &|area| profiles_on(area, &first, a),
    )?;
    let md = markdown(&exp, &results, opts.scale);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let identity: Vec<(&str, &str, usize, u64)> = results
        .iter()
        .map(|r| {
            (
                r.label.as_str(),
                r.case_label.as_str(),
                r.realisation,
                r.seed,
            )
        })
        .collect();
    let mut columns = crate::report::identity_columns(&identity);
    let number = |name: &str, value: &dyn Fn(&PlanetCaseResult) -> f64| {
        Column::new(name.into(), results.iter().map(value).collect::<Vec<f64>>())
    };
    let year_particles = exp.disc.particles as f64 * exp.physics.duration_years;
    columns.extend([
        number("gap_depth", &|r| r.numbers.gap_depth),
        number("gap_width_au", &|r| r.numbers.gap_width),
        number("gap_floor", &gap_floor),
        number("gap_width_half_depth_au", &width_half_depth),
        number("trough_inner", &|r| trough_of(r, |g| g.inner).0),
        number("trough_inner_radius_au", &|r| trough_of(r, |g| g.inner).1),
        number("trough_inner_particles", &|r| trough_of(r, |g| g.inner).2),
        number("trough_outer", &|r| trough_of(r, |g| g.outer).0),
        number("trough_outer_radius_au", &|r| trough_of(r, |g| g.outer).1),
        number("trough_outer_particles", &|r| trough_of(r, |g| g.outer).2),
        number("smoothing_length_at_orbit_au", &|r| {
            r.numbers.smoothing_length_at_orbit
        }),
        number("mean_multiplier_away", &|r| r.numbers.multiplier_away),
        number("mean_multiplier_wake", &|r| r.numbers.multiplier_wake),
        number("dissipation_linear_away", &|r| {
            r.numbers.dissipation_away.linear
        }),
        number("dissipation_quadratic_away", &|r| {
            r.numbers.dissipation_away.quadratic
        }),
        number("dissipation_quadratic_unswitched_away", &|r| {
            r.numbers.dissipation_away.quadratic_unswitched
        }),
        number("dissipation_linear_wake", &|r| {
            r.numbers.dissipation_wake.linear
        }),
        number("dissipation_quadratic_wake", &|r| {
            r.numbers.dissipation_wake.quadratic
        }),
        number("dissipation_quadratic_unswitched_wake", &|r| {
            r.numbers.dissipation_wake.quadratic_unswitched
        }),
        number("accreted_planet_msun", &|r| r.accreted_planet),
        number("accreted_star_msun", &|r| r.accreted_star),
        number("wall_time_s", &|r| r.wall_seconds),
        Column::new(
            "particles".into(),
            vec![exp.disc.particles as u64; results.len()],
        ),
        Column::new(
            "particle_updates".into(),
            results
                .iter()
                .map(|r| r.total_particle_updates)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "substeps".into(),
            results.iter().map(|r| r.total_substeps).collect::<Vec<_>>(),
        ),
        number("updates_per_particle_year", &|r| {
            r.total_particle_updates as f64 / year_particles
        }),
    ]);
    let mut frame = DataFrame::new_infer_height(columns)?;
    for (k, radius) in exp.output.wake_radii.iter().enumerate() {
        frame.with_column(Column::new(
            format!("wake_contrast_{radius}au").into(),
            results
                .iter()
                .map(|r| r.numbers.wake_contrast[k])
                .collect::<Vec<_>>(),
        ))?;
    }
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    let record = toml::toml! {
        experiment = (exp.experiment.name.clone())
        scale = (crate::merge::scale_name(opts.scale))
        seed = (seed as i64)
        seeds = (n as i64)
        threads = (threads as i64)
        git_commit = (runner::git_commit())
        total_wall_seconds = (start.elapsed().as_secs_f64())
        phases = (sph_core::PhaseSeconds::NAMES.to_vec())
        case_labels = (results.iter().map(|r| r.label.clone()).collect::<Vec<_>>())
        case_wall_seconds = (results.iter().map(|r| r.wall_seconds).collect::<Vec<f64>>())
        case_particle_updates = (results.iter().map(|r| r.particle_updates as i64).collect::<Vec<i64>>())
        case_mean_active_fraction = (results.iter().map(|r| r.mean_active_fraction).collect::<Vec<f64>>())
        case_phase_seconds = (results.iter().map(|r| r.phase_seconds.to_vec()).collect::<Vec<_>>())
        case_timed_particle_updates = (results.iter().map(|r| r.timed_updates as i64).collect::<Vec<i64>>())
        case_resumed_from_years = (results.iter().map(|r| r.resumed_from_years.unwrap_or(0.0)).collect::<Vec<f64>>())
        step_criteria = (sph_core::StepCriteria::NAMES.to_vec())
        case_step_criteria_percent = (results.iter().map(|r| {
            let c = r.step_criteria;
            c.as_array().iter().map(|&n| 100.0 * c.share(n)).collect::<Vec<f64>>()
        }).collect::<Vec<_>>())
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok((md, results))
}

#[cfg(test)]
mod tests {
    use super::resume_years;

    #[test]
    fn a_resume_time_prints_as_the_checkpoint_time() {
        // Forty steps of 5.3 yr sum to 212.00000000000014, not 212.
        let t = (0..40).fold(0.0, |t, _| t + 5.3);
        assert_ne!(t, 212.0);
        assert_eq!(format!("{}", resume_years(t)), "212");
        assert_eq!(format!("{}", resume_years(152.5)), "152.5");
    }
}

//! One case of a ring: its evolution, what is measured on it (Σ_max, s², the alignments),
//! the cache of finished cases, and all cases of a file run in parallel.

use super::{AlignmentSettings, Case, RingExperiment};
use crate::ic::gaussian_ring;
use crate::runner::{Progress, RunCache};
use diagnostics::alignment::{self, AlignmentParams, Alignments, Membership};
use diagnostics::profile::{Profile, surface_density};
use diagnostics::ring;
use rayon::prelude::*;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, StepStats, Vector};
use std::sync::Arc;
use std::time::Instant;

/// Everything measured in one case (serialised whole for `--merge`, but for the snapshot,
/// which is a file of its own).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RingCaseResult {
    pub label: String,
    /// The file's case this is a realisation of, which realisation (0-based) and the seed
    /// its initial state was drawn from.
    #[serde(default)]
    pub case_label: String,
    #[serde(default)]
    pub realisation: usize,
    #[serde(default)]
    pub seed: u64,
    pub alpha: f64,
    pub switch: String,
    pub av_only_where_converging: bool,
    pub pressure: bool,
    pub ours: bool,
    pub times_years: Vec<f64>,
    pub sigma_max: Vec<f64>,
    pub radial_variance: Vec<f64>,
    /// Mean AV multiplier f over all particles at each sample.
    pub mean_multiplier: Vec<f64>,
    /// Mass-weighted mean smoothing length h̄ (au) at each sample.
    #[serde(default)]
    pub mean_smoothing_length: Vec<f64>,
    pub profile_start: Profile,
    pub profile_end: Profile,
    pub delta_sigma: f64,
    pub delta_sigma_trend: f64,
    /// 100 Δs²/s²(0).
    pub variance_growth: f64,
    /// ν_eff = Δs²/(6t) in au²/yr.
    pub effective_viscosity: f64,
    /// K = α c h̄ / ν_eff with the run-averaged h̄ ([`ring::viscosity_constant`]).
    #[serde(default)]
    pub viscosity_constant: f64,
    /// The Shakura-Sunyaev α of ν_eff at the ring's radius ([`ring::shakura_sunyaev_alpha`]).
    #[serde(default)]
    pub alpha_ss: f64,
    pub wall_seconds: f64,
    pub stats: StepStats,
    /// Times (yr) of the alignment measurements (empty without `[alignments]`).
    pub alignment_times_years: Vec<f64>,
    /// δA± at those times, both readings: [particle included, neighbours only].
    pub alignments: Vec<[Alignments; 2]>,
    /// δA± at the same times with h from an exact neighbour count
    /// ([`alignment::exact_count_smoothing_lengths`]) instead of the engine's density-based
    /// h, both readings (empty without `[alignments]`, or read back from a table without).
    #[serde(default)]
    pub alignments_exact_count_h: Vec<[Alignments; 2]>,
    /// The final positions and smoothing lengths (kept in memory for maps).
    #[serde(with = "vectors")]
    pub final_position: Vec<Vector<2>>,
    pub final_smoothing_length: Vec<f64>,
    /// +1 for an anticlockwise ring, −1 for a clockwise one (from its angular momentum).
    pub rotation_sense: f64,
    /// Every particle at the end (written as `snapshots/<label>.parquet`); none for a case
    /// read back from an earlier run's tables.
    #[serde(skip)]
    pub final_snapshot: Option<Arc<crate::snapshot::ParticleSnapshot>>,
}

impl crate::ensemble::Realised for RingCaseResult {
    fn case_label(&self) -> &str {
        if self.case_label.is_empty() {
            &self.label
        } else {
            &self.case_label
        }
    }
    fn realisation(&self) -> usize {
        self.realisation
    }
    fn is_row(&self, row: &crate::paper::Row) -> bool {
        !self.ours
            && !self.av_only_where_converging
            && (self.alpha - row.alpha).abs() < 1e-9
            && self.switch == row.switch
            && self.pressure == row.pressure
    }
}

/// 2D vectors as pairs, for serde.
mod vectors {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use sph_core::Vector;

    pub fn serialize<S: Serializer>(v: &[Vector<2>], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|x| [x[0], x[1]])
            .collect::<Vec<[f64; 2]>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vector<2>>, D::Error> {
        Ok(Vec::<[f64; 2]>::deserialize(d)?
            .into_iter()
            .map(|[x, y]| Vector::<2>::new(x, y))
            .collect())
    }
}

/// Both readings of the alignment measurement (Sect. 6.2) on a snapshot.
pub fn measure_alignments(
    settings: &AlignmentSettings,
    position: &[Vector<2>],
    smoothing_length: &[f64],
    rotation_sense: f64,
) -> [Alignments; 2] {
    [Membership::IncludeSelf, Membership::NeighboursOnly].map(|membership| {
        let prm = AlignmentParams {
            radius_factor: settings.radius_factor,
            threshold: settings.threshold,
            membership,
        };
        alignment::alignments(position, smoothing_length, rotation_sense, &prm)
    })
}

/// The engine configuration of a case.
pub fn simulation_config(exp: &RingExperiment, case: &Case) -> SimulationConfig {
    let p = &exp.physics;
    exp.numerics.engine_config(
        case.pressure.unwrap_or(p.pressure),
        sph_core::eos::SoundSpeed::isothermal(p.temperature, p.mean_molecular_weight),
        case.alpha,
        p.beta,
        cfg_gate(exp, case),
    )
}

/// Runs one case.
pub fn run_case(
    exp: &RingExperiment,
    case: &Case,
    seed: u64,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<RingCaseResult> {
    let r = &exp.ring;
    let seed = crate::rng::realisation_seed(seed, case.realisation);
    let (pos, vel, mass) = gaussian_ring(r, seed);
    let h0 = crate::ic::ring_initial_h(r, exp.numerics.neighbours, mass[0]);
    let particles = Particles::new(pos, vel, mass, h0)?;
    let cfg = simulation_config(exp, case);
    let switch = case.switch.build::<2>(case.alpha)?;
    let start = Instant::now();
    let mut sim = Simulation::new(particles, vec![PointMass::star(r.star_mass)], cfg, switch)?;
    let d = &exp.diagnostics;
    let profile = |s: &Simulation<2>| {
        surface_density(
            &s.particles.position,
            &s.particles.mass,
            d.r_min,
            d.r_max,
            d.bins,
        )
    };
    let blocks = (exp.physics.duration_years / exp.numerics.sample_interval_years).round() as usize;
    let mut times = vec![0.0];
    let profile_start = profile(&sim);
    let mut sigma_max = vec![profile_start.maximum()];
    let mut variance = vec![ring::radial_moments(&sim.particles.position, &sim.particles.mass).1];
    let mean_f = |s: &Simulation<2>| {
        s.particles.av_multiplier.iter().sum::<f64>() / s.particles.len() as f64
    };
    let mut mean_multiplier = vec![mean_f(&sim)];
    let mean_h = |s: &Simulation<2>| {
        let p = &s.particles;
        let m: f64 = p.mass.iter().sum();
        p.mass
            .iter()
            .zip(&p.smoothing_length)
            .map(|(m, h)| m * h)
            .sum::<f64>()
            / m
    };
    let mut mean_smoothing_length = vec![mean_h(&sim)];
    let sense = alignment::rotation_sense(&sim.particles.position, &sim.particles.velocity);
    let align_every = exp
        .alignments
        .as_ref()
        .map(|a| (a.interval_years / exp.numerics.sample_interval_years).round() as usize);
    let (mut alignment_times, mut alignments, mut alignments_exact_count_h) =
        (Vec::new(), Vec::new(), Vec::new());
    let count = exp.numerics.neighbours.round() as usize;
    let mut measure = |s: &Simulation<2>, t: f64| {
        if let Some(a) = &exp.alignments {
            let p = &s.particles;
            alignment_times.push(t);
            alignments.push(measure_alignments(
                a,
                &p.position,
                &p.smoothing_length,
                sense,
            ));
            let h =
                alignment::exact_count_smoothing_lengths(&p.position, &p.smoothing_length, count);
            alignments_exact_count_h.push(measure_alignments(a, &p.position, &h, sense));
        }
    };
    measure(&sim, 0.0);
    for k in 1..=blocks {
        if crate::runner::stop_requested() {
            return Err(CaseStopped {
                label: case.label.clone(),
                years: (k - 1) as f64 * exp.numerics.sample_interval_years,
            }
            .into());
        }
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        times.push(k as f64 * exp.numerics.sample_interval_years);
        sigma_max.push(profile(&sim).maximum());
        variance.push(ring::radial_moments(&sim.particles.position, &sim.particles.mass).1);
        mean_multiplier.push(mean_f(&sim));
        mean_smoothing_length.push(mean_h(&sim));
        if align_every.is_some_and(|e| k % e == 0 || k == blocks) {
            measure(&sim, k as f64 * exp.numerics.sample_interval_years);
        }
        bar.set_position((k as f64 * exp.numerics.sample_interval_years) as u64);
        bar.set_message(format!("{} steps", sim.stats().substeps));
    }
    bar.finish();
    let profile_end = profile(&sim);
    let duration = *times.last().unwrap_or(&0.0);
    let (v0, v1) = (variance[0], *variance.last().unwrap_or(&variance[0]));
    let nu = ring::effective_viscosity(v0, v1, duration);
    let (c, omega) = sound_speed_and_angular_velocity(exp);
    let h_bar = mean_smoothing_length.iter().sum::<f64>() / mean_smoothing_length.len() as f64;
    Ok(RingCaseResult {
        label: case.label.clone(),
        case_label: case.case_label.clone(),
        realisation: case.realisation,
        seed,
        alpha: case.alpha,
        switch: case.switch.label().to_owned(),
        av_only_where_converging: cfg_gate(exp, case),
        pressure: case.pressure.unwrap_or(exp.physics.pressure),
        ours: case.ours,
        delta_sigma: ring::delta_sigma_percent(
            sigma_max[0],
            *sigma_max.last().unwrap_or(&sigma_max[0]),
        ),
        delta_sigma_trend: ring::delta_sigma_trend_percent(&times, &sigma_max),
        variance_growth: 100.0 * (v1 - v0) / v0,
        effective_viscosity: nu,
        // K is defined where AV acts (α > 0).
        viscosity_constant: if case.alpha > 0.0 {
            ring::viscosity_constant(case.alpha, c, h_bar, nu)
        } else {
            f64::NAN
        },
        alpha_ss: ring::shakura_sunyaev_alpha(nu, c, omega),
        times_years: times,
        sigma_max,
        radial_variance: variance,
        mean_multiplier,
        mean_smoothing_length,
        profile_start,
        profile_end,
        wall_seconds: start.elapsed().as_secs_f64(),
        stats: sim.stats(),
        alignment_times_years: alignment_times,
        alignments,
        alignments_exact_count_h,
        final_position: sim.particles.position.clone(),
        final_smoothing_length: sim.particles.smoothing_length.clone(),
        rotation_sense: sense,
        final_snapshot: Some(Arc::new(crate::snapshot::ParticleSnapshot::of(&sim))),
    })
}

/// A case of an earlier run read back from its tables (`repro table3 --resume`): what
/// identifies it, its δA± series and its work counters. What the tables do not hold (Σ
/// series and profiles, final positions) is empty and the ring-spreading numbers are NaN;
/// only the alignment reports take such results.
pub fn read_back_result(
    exp: &RingExperiment,
    case: &Case,
    alignment_times_years: Vec<f64>,
    alignments: Vec<[Alignments; 2]>,
    wall_seconds: f64,
    stats: StepStats,
) -> RingCaseResult {
    let empty = || Profile {
        edges: Vec::new(),
        sigma: Vec::new(),
    };
    RingCaseResult {
        label: case.label.clone(),
        case_label: case.case_label.clone(),
        realisation: case.realisation,
        seed: crate::rng::realisation_seed(exp.experiment.seed, case.realisation),
        alpha: case.alpha,
        switch: case.switch.label().to_owned(),
        av_only_where_converging: cfg_gate(exp, case),
        pressure: case.pressure.unwrap_or(exp.physics.pressure),
        ours: case.ours,
        times_years: Vec::new(),
        sigma_max: Vec::new(),
        radial_variance: Vec::new(),
        mean_multiplier: Vec::new(),
        mean_smoothing_length: Vec::new(),
        profile_start: empty(),
        profile_end: empty(),
        delta_sigma: f64::NAN,
        delta_sigma_trend: f64::NAN,
        variance_growth: f64::NAN,
        effective_viscosity: f64::NAN,
        viscosity_constant: f64::NAN,
        alpha_ss: f64::NAN,
        wall_seconds,
        stats,
        alignment_times_years,
        alignments,
        alignments_exact_count_h: Vec::new(),
        final_position: Vec::new(),
        final_smoothing_length: Vec::new(),
        rotation_sense: f64::NAN,
        final_snapshot: None,
    }
}

/// The isothermal sound speed of `[physics]` in au/yr and the Kepler angular velocity at the
/// ring's radius in 1/yr (the units of ν_eff).
fn sound_speed_and_angular_velocity(exp: &RingExperiment) -> (f64, f64) {
    use sph_core::units;
    let p = &exp.physics;
    let per_year = 1.0 / units::code_to_years(1.0);
    let c = units::isothermal_sound_speed(p.temperature, p.mean_molecular_weight) * per_year;
    let period = units::code_to_years(units::kepler_period(exp.ring.radius, exp.ring.star_mass));
    (c, 2.0 * std::f64::consts::PI / period)
}

fn cfg_gate(exp: &RingExperiment, case: &Case) -> bool {
    case.av_only_where_converging
        .unwrap_or(exp.physics.av_only_where_converging)
}

/// Files a result made elsewhere (`--merge`) in the run cache as the run of `case`.
pub fn cache_result(
    cache: &RunCache,
    exp: &RingExperiment,
    case: &Case,
    seed: u64,
    result: RingCaseResult,
) -> anyhow::Result<()> {
    cache.insert(cache_key(exp, case, seed), result)
}

/// The cache key of a case: every input of [`run_case`] except the label.
fn cache_key(exp: &RingExperiment, case: &Case, seed: u64) -> String {
    // Options a case may leave to [physics] enter with their effective values, so that a
    // case that says `pressure = false` and one that inherits it share a run.
    let unlabelled = Case {
        label: String::new(),
        case_label: String::new(),
        ours: false,
        pressure: Some(case.pressure.unwrap_or(exp.physics.pressure)),
        av_only_where_converging: Some(cfg_gate(exp, case)),
        ..case.clone()
    };
    format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{seed}",
        exp.ring,
        exp.physics,
        exp.numerics,
        exp.diagnostics,
        exp.alignments,
        unlabelled,
        simulation_config(exp, case),
    )
}

/// Writes the final snapshot of every case that has one to `dir/<label>.parquet` (labels
/// as file names, [`crate::validate::file_label`]).
pub fn write_snapshots(results: &[RingCaseResult], dir: &std::path::Path) -> anyhow::Result<()> {
    for r in results {
        if let Some(snap) = &r.final_snapshot {
            snap.write(&dir.join(format!("{}.parquet", crate::validate::file_label(&r.label))))?;
        }
    }
    Ok(())
}

/// A case that Ctrl-C stopped at the block boundary after `years`.
#[derive(Debug, thiserror::Error)]
#[error("case `{label}` stopped at t = {years} yr")]
pub struct CaseStopped {
    pub label: String,
    pub years: f64,
}

/// What [`run_all`] returns when Ctrl-C stopped some of its cases: the cases that had
/// finished (in the file's order) and where the others stopped.
#[derive(thiserror::Error)]
#[error("{} of the cases finished, {} stopped", finished.len(), stopped.len())]
pub struct RingStopped {
    pub finished: Vec<RingCaseResult>,
    pub stopped: Vec<CaseStopped>,
}

impl std::fmt::Debug for RingStopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let labels: Vec<&str> = self.finished.iter().map(|r| r.label.as_str()).collect();
        f.debug_struct("RingStopped")
            .field("finished", &labels)
            .field("stopped", &self.stopped)
            .finish()
    }
}

/// Runs every case of the experiment (or those whose labels are in `only`), in parallel over
/// cases (each case is itself parallel over particles); results come back in the file's
/// order. Cases already in `cache` are not run again. After Ctrl-C every running case stops
/// at its next block and the error is a [`RingStopped`].
pub fn run_all(
    exp: &RingExperiment,
    seed: u64,
    progress: &Progress,
    cache: &RunCache,
) -> anyhow::Result<Vec<RingCaseResult>> {
    let known: Vec<Option<RingCaseResult>> = exp
        .cases
        .iter()
        .map(|c| cache.get::<RingCaseResult>(&cache_key(exp, c, seed)))
        .collect::<anyhow::Result<_>>()?;
    let todo: Vec<&Case> = exp
        .cases
        .iter()
        .zip(&known)
        .filter(|(_, k)| k.is_none())
        .map(|(c, _)| c)
        .collect();
    let bars: Vec<_> = todo
        .iter()
        .map(|c| progress.bar(&c.label, exp.physics.duration_years.round() as u64))
        .collect();
    let outcomes: Vec<anyhow::Result<RingCaseResult>> = todo
        .par_iter()
        .zip(bars.par_iter())
        .map(|(case, bar)| run_case(exp, case, seed, bar))
        .collect();
    let mut fresh = Vec::new();
    let mut stopped = Vec::new();
    for outcome in outcomes {
        match outcome {
            Ok(r) => fresh.push(r),
            Err(e) => match e.downcast::<CaseStopped>() {
                Ok(s) => stopped.push(s),
                Err(other) => return Err(other),
            },
        }
    }
    if !stopped.is_empty() {
        let mut finished: Vec<RingCaseResult> = known.into_iter().flatten().collect();
        finished.extend(fresh);
        finished.sort_by_key(|r| exp.cases.iter().position(|c| c.label == r.label));
        return Err(RingStopped { finished, stopped }.into());
    }
    for (case, r) in todo.iter().zip(&fresh) {
        cache.insert(cache_key(exp, case, seed), r.clone())?;
    }
    let mut fresh = fresh.into_iter();
    Ok(exp
        .cases
        .iter()
        .zip(known)
        .map(|(case, k)| {
            let mut r = k.unwrap_or_else(|| fresh.next().expect("one result per case run"));
            r.label = case.label.clone();
            r.case_label = case.case_label.clone();
            r.ours = case.ours;
            r
        })
        .collect())
}

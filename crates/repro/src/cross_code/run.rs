//! One case: the dump's state evolved to the other code's time, and the measures both ends
//! are taken with.

use super::{CrossCase, CrossCodeExperiment, ProfileBins};
use crate::phantom_dump::{DumpParticles, PhantomDump};
use crate::runner;
use anyhow::Context;
use diagnostics::alignment::{self, AlignmentParams, Membership};
use diagnostics::profile::{Profile, surface_density};
use diagnostics::ring::radial_moments;
use serde::{Deserialize, Serialize};
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, TimeStepping, Vector};
use std::path::Path;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RingState {
    pub time: f64,
    pub particles: usize,
    pub accreted: usize,
    pub mean_radius: f64,
    pub radial_variance: f64,
    pub sigma_max: f64,
    pub prograde_percent: f64,
    pub retrograde_percent: f64,
    pub sigma: Vec<f64>,
}

pub(crate) fn measure_state(
    position: &[Vector<3>],
    velocity: &[Vector<3>],
    mass: &[f64],
    h: &[f64],
    time: f64,
    accreted: usize,
    bins: &ProfileBins,
) -> (RingState, Profile) {
    let profile = surface_density(position, mass, bins.r_min, bins.r_max, bins.bins);
    let (mean_radius, radial_variance) = radial_moments(position, mass);
    let sense = alignment::rotation_sense(position, velocity);
    let a = alignment::alignments(
        position,
        h,
        sense,
        &AlignmentParams {
            membership: Membership::IncludeSelf,
            ..AlignmentParams::default()
        },
    );
    (
        RingState {
            time,
            particles: position.len(),
            accreted,
            mean_radius,
            radial_variance,
            sigma_max: profile.maximum(),
            prograde_percent: a.prograde_percent,
            retrograde_percent: a.retrograde_percent,
            sigma: profile.sigma.clone(),
        },
        profile,
    )
}

pub(crate) fn measure_dump(d: &DumpParticles, bins: &ProfileBins) -> RingState {
    let v = d
        .velocity
        .clone()
        .unwrap_or_else(|| vec![Vector::<3>::zeros(); d.position.len()]);
    measure_state(
        &d.position,
        &v,
        &d.mass,
        &d.smoothing_length,
        d.time,
        d.inactive,
        bins,
    )
    .0
}

/// One case: ours at the end, the other code's dump at its time, and the run's cost.
#[derive(Debug, Clone)]
pub struct CrossResult {
    pub label: String,
    pub compare_label: String,
    pub ours: RingState,
    pub theirs: RingState,
    /// Ours at the end fraction's time; `theirs` is the other code's full run.
    pub end_fraction: f64,
    pub wall_seconds: f64,
    pub particle_updates: u64,
}

pub(crate) fn run_case(
    exp: &CrossCodeExperiment,
    root: &Path,
    initial: &DumpParticles,
    case: &CrossCase,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<CrossResult> {
    let theirs = PhantomDump::read(&root.join(&case.compare))?.particles(true)?;
    let end = initial.time + (theirs.time - initial.time) * exp.end_fraction;
    let n = &exp.numerics;
    let sound_speed = initial
        .sound_speed
        .context("the initial dump's equation of state is not isothermal")?;
    let (length, mass_factor, _) = initial.to_ours;
    let config = sph_core::SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(initial.hfact, 3),
        pressure: case.pressure,
        sound_speed,
        alpha: case.alpha,
        beta: case.beta,
        courant: n.courant,
        acceleration_factor: n.acceleration_factor,
        orbit_fraction: n.orbit_fraction,
        dt_max: (end - initial.time) / n.samples as f64,
        max_levels: n.max_levels,
        stepping: TimeStepping::Block,
        point_mass_forces: n.point_mass_forces,
        courant_signal: n.courant_signal,
        h_tolerance: n.h_tolerance,
        ..Default::default()
    };
    let mut particles = Particles::new(
        initial.position.clone(),
        initial
            .velocity
            .clone()
            .context("the initial dump has no velocities")?,
        initial.mass.clone(),
        initial.smoothing_length[0],
    )?;
    particles.smoothing_length = initial.smoothing_length.clone();
    let star = PointMass::star(exp.star.mass * mass_factor)
        .with_accretion_radius(exp.star.accretion_radius * length);
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(
        particles,
        vec![star],
        config,
        case.switch.build::<3>(case.alpha)?,
    )
    .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
    for s in 1..=n.samples {
        runner::stop_point(|| {
            format!(
                "case `{}` stopped at sample {} of {}; nothing was written (this kind has no checkpoints: rerun to start again)",
                case.label,
                s - 1,
                n.samples
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        bar.set_position(s as u64);
    }
    bar.finish();
    let p = &sim.particles;
    let accreted = sim.accreted().iter().map(|a| a.particles).sum();
    let (ours, _) = measure_state(
        &p.position,
        &p.velocity,
        &p.mass,
        &p.smoothing_length,
        initial.time + sim.time(),
        accreted,
        &exp.profile,
    );
    Ok(CrossResult {
        label: case.label.clone(),
        compare_label: case.compare_label.clone().unwrap_or_else(|| "—".into()),
        ours,
        theirs: measure_dump(&theirs, &exp.profile),
        end_fraction: exp.end_fraction,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_updates: sim.stats().particle_updates,
    })
}

/// Δs², the growth of the radial variance from the initial state (au²).
pub(crate) fn growth(end: &RingState, start: &RingState) -> f64 {
    end.radial_variance - start.radial_variance
}

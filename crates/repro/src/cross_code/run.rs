//! One case: the dump's state evolved to the other code's time, and the measures both ends
//! are taken with.

use super::{CrossCase, CrossCodeExperiment, ProfileBins};
use crate::readers::phantom_dump::{DumpParticles, PhantomDump};
use crate::runner;
use anyhow::Context;
use diagnostics::alignment::{self, AlignmentParams, Membership};
use diagnostics::profile::{Profile, surface_density};
use diagnostics::ring::radial_moments;
use serde::{Deserialize, Serialize};
use sph_core::forces::ViscosityTerms;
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
    /// How our pair AV was written, and whether the case has any (α or β above zero).
    pub viscosity_terms: ViscosityTerms,
    pub viscous: bool,
    /// Ours again with every step criterion halved (`numerics.halved_steps`).
    pub ours_halved: Option<RingState>,
    /// The other code's run with its step criteria halved (`compare_halved`).
    pub theirs_halved: Option<RingState>,
    /// The particles each code's star took, by the other code's identity (`iorig`).
    pub accreted_ours: Vec<i64>,
    pub accreted_theirs: Vec<i64>,
}

/// The engine configuration of `case` on the dump's state, ending at `end` (our units);
/// `step_scale` multiplies every step criterion (1, or ½ for the time-step error).
fn engine_config(
    exp: &CrossCodeExperiment,
    initial: &DumpParticles,
    case: &CrossCase,
    end: f64,
    step_scale: f64,
) -> anyhow::Result<sph_core::SimulationConfig> {
    let n = &exp.numerics;
    let sound_speed = initial
        .sound_speed
        .context("the initial dump's equation of state is not isothermal")?;
    Ok(sph_core::SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(initial.hfact, 3),
        pressure: case.pressure,
        sound_speed,
        alpha: case.alpha,
        beta: case.beta,
        courant: n.courant * step_scale,
        acceleration_factor: n.acceleration_factor * step_scale,
        orbit_fraction: n.orbit_fraction * step_scale,
        dt_max: (end - initial.time) / case.samples(n) as f64,
        max_levels: n.max_levels,
        stepping: TimeStepping::Block,
        point_mass_forces: n.point_mass_forces,
        courant_signal: n.courant_signal,
        h_tolerance: n.h_tolerance,
        viscosity_terms: case.viscosity_terms,
        ..Default::default()
    })
}

/// The dump's particles as the engine's, h taken as the first guess of each solve.
fn particles_of(initial: &DumpParticles) -> anyhow::Result<Particles<3>> {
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
    Ok(particles)
}

/// Our SPH acceleration (pressure and AV, no star) and smoothing length of every particle
/// of the dump's state, in the dump's order, as `case` computes them.
pub(crate) fn sph_accelerations(
    exp: &CrossCodeExperiment,
    initial: &DumpParticles,
    case: &CrossCase,
) -> anyhow::Result<(Vec<Vector<3>>, Vec<f64>)> {
    let config = engine_config(exp, initial, case, initial.time + 1.0, 1.0)?;
    let sim = Simulation::new(
        particles_of(initial)?,
        vec![],
        config,
        case.switch.build::<3>(case.alpha)?,
    )
    .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
    let p = &sim.particles;
    let mut a = vec![Vector::<3>::zeros(); p.len()];
    let mut h = vec![0.0; p.len()];
    for (k, &id) in p.id.iter().enumerate() {
        a[id as usize] = p.acceleration[k];
        h[id as usize] = p.smoothing_length[k];
    }
    Ok((a, h))
}

/// The other code's SPH acceleration over its one short step from `initial` to `step`
/// (same particles, same order): (v₁ − v₀)/Δt less the star's mean pull over the step,
/// ½ [g(x₀) + g(x₁)], g(x) = −G M x/|x|³. A kick-drift-kick step of length Δt changes v by
/// ½ Δt [a(t₀) + a(t₁)] (Phantom's leapfrog, its star's pull in the same kicks when its
/// external-force step exceeds Δt), so this is the SPH acceleration at t₀ to O(Δt ȧ).
pub(crate) fn their_sph_accelerations(
    initial: &DumpParticles,
    step: &DumpParticles,
    star_mass: f64,
) -> anyhow::Result<Vec<Vector<3>>> {
    let (v0, v1) = (
        initial
            .velocity
            .as_ref()
            .context("the initial dump has no velocities")?,
        step.velocity
            .as_ref()
            .context("the step dump has no velocities")?,
    );
    let dt = step.time - initial.time;
    let pull = |x: &Vector<3>| -star_mass * x / x.norm().powi(3);
    Ok((0..v0.len())
        .map(|i| {
            (v1[i] - v0[i]) / dt - 0.5 * (pull(&initial.position[i]) + pull(&step.position[i]))
        })
        .collect())
}

/// One case's run: ours evolved to the time of `compare` (its end fraction), with the step
/// criteria scaled by `step_scale`; the final state and the identities of the particles the
/// star took.
fn evolve(
    exp: &CrossCodeExperiment,
    initial: &DumpParticles,
    case: &CrossCase,
    end: f64,
    step_scale: f64,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(RingState, Vec<i64>, u64)> {
    let n = &exp.numerics;
    let (length, mass_factor, _) = initial.to_ours;
    let config = engine_config(exp, initial, case, end, step_scale)?;
    let star = PointMass::star(exp.star.mass * mass_factor)
        .with_accretion_radius(exp.star.accretion_radius * length);
    let mut sim = Simulation::new(
        particles_of(initial)?,
        vec![star],
        config,
        case.switch.build::<3>(case.alpha)?,
    )
    .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
    let samples = case.samples(n);
    for s in 1..=samples {
        runner::stop_point(|| {
            format!(
                "case `{}` stopped at sample {} of {}; nothing was written (this kind has no checkpoints: rerun to start again)",
                case.label,
                s - 1,
                samples
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        bar.inc(1);
    }
    let p = &sim.particles;
    let accreted = sim.accreted().iter().map(|a| a.particles).sum();
    let (state, _) = measure_state(
        &p.position,
        &p.velocity,
        &p.mass,
        &p.smoothing_length,
        initial.time + sim.time(),
        accreted,
        &exp.profile,
    );
    let mut kept = vec![false; initial.position.len()];
    for &id in &p.id {
        kept[id as usize] = true;
    }
    let taken = (0..kept.len())
        .filter(|&k| !kept[k])
        .map(|k| initial.iorig[k])
        .collect();
    Ok((state, taken, sim.stats().particle_updates))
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
    let start = std::time::Instant::now();
    let (ours, accreted_ours, particle_updates) = evolve(exp, initial, case, end, 1.0, bar)?;
    let wall_seconds = start.elapsed().as_secs_f64();
    let ours_halved = if exp.numerics.halved_steps {
        Some(evolve(exp, initial, case, end, 0.5, bar)?.0)
    } else {
        None
    };
    bar.finish();
    let theirs_halved = match &case.compare_halved {
        Some(path) => Some(measure_dump(
            &PhantomDump::read(&root.join(path))?.particles(true)?,
            &exp.profile,
        )),
        None => None,
    };
    let mut accreted_theirs = theirs.inactive_iorig.clone();
    accreted_theirs.sort_unstable();
    Ok(CrossResult {
        label: case.label.clone(),
        compare_label: case.compare_label.clone().unwrap_or_else(|| "—".into()),
        ours,
        theirs: measure_dump(&theirs, &exp.profile),
        end_fraction: exp.end_fraction,
        wall_seconds,
        particle_updates,
        viscosity_terms: case.viscosity_terms,
        viscous: case.alpha > 0.0 || case.beta > 0.0,
        ours_halved,
        theirs_halved,
        accreted_ours,
        accreted_theirs,
    })
}

/// The largest difference of two Σ(R) profiles in any annulus, as a fraction of the second's
/// peak.
pub(crate) fn largest_sigma_difference(ours: &RingState, theirs: &RingState) -> f64 {
    let peak = theirs.sigma.iter().copied().fold(0.0, f64::max);
    ours.sigma
        .iter()
        .zip(&theirs.sigma)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / peak
}

/// Δs², the growth of the radial variance from the initial state (au²).
pub(crate) fn growth(end: &RingState, start: &RingState) -> f64 {
    end.radial_variance - start.radial_variance
}

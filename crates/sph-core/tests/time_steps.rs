//! Which criterion sets each particle's step (`StepStats::step_criteria`): on rings of test
//! particles about a star (no pressure, no AV, so only the star's pull acts), where the
//! criteria have closed forms: |a| = GM/r², Ω = sqrt(GM/r³), and h of order the ring's
//! spacing. Each run is set up so that one criterion is smaller than the others by a
//! factor of three or more at every particle, and must then set every step. These runs
//! put the star's pull in the SPH step (`PointMassForces::InStep`), where every criterion
//! sees it; the last test substeps it.
mod common;
use sph_core::gravity::PointMass;
use sph_core::switch::NoSwitch;
use sph_core::{
    Particles, PointMassForces, Simulation, SimulationConfig, StepCriteria, StepStats, TimeStepping,
};

/// Rings of 64 test particles at each radius, run for one dt_max with the pull in the step;
/// the criterion counts.
fn criteria(radii: &[f64], cfg: SimulationConfig) -> (StepCriteria, u64) {
    let stats = run_rings(
        radii,
        SimulationConfig {
            point_mass_forces: PointMassForces::InStep,
            ..cfg
        },
    );
    (stats.step_criteria, stats.particle_updates)
}

/// Rings of 64 test particles at each radius, run for one dt_max; the work counters.
fn run_rings(radii: &[f64], cfg: SimulationConfig) -> StepStats {
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for &r in radii {
        let (p, v) = common::kepler_ring(r, 64, 1.0);
        pos.extend(p);
        vel.extend(v);
    }
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1e-12; n], 1.0).unwrap();
    let cfg = SimulationConfig {
        neighbours: 8.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        max_levels: 12,
        ..cfg
    };
    let mut sim = Simulation::new(p, vec![PointMass::star(1.0)], cfg, Box::new(NoSwitch)).unwrap();
    sim.advance_block().unwrap();
    sim.stats()
}

// At r = 10 (spacing 2π·10/64 ≈ 1, h ≈ 1): C_acc sqrt(h/|a|) ≈ 0.3 · 10 = 3,
// f_orb 2π/Ω = (1/200) · 2π · 31.6 ≈ 0.99; the Courant step has no signal speed to limit it.

#[test]
fn the_orbit_fraction_sets_every_step_where_it_is_the_smallest() {
    let cfg = SimulationConfig {
        dt_max: 10.0,
        ..Default::default()
    };
    let (c, updates) = criteria(&[10.0], cfg);
    assert_eq!(c.steps(), updates, "every update chose a step");
    assert_eq!(c.orbit_fraction, c.steps(), "{c:?}");
    assert_eq!(c.held_by_level_limits, 0, "{c:?}");
}

#[test]
fn dt_max_sets_every_step_where_it_is_the_smallest() {
    let cfg = SimulationConfig {
        dt_max: 0.3,
        ..Default::default()
    };
    let (c, updates) = criteria(&[10.0], cfg);
    assert_eq!(c.dt_max, updates, "{c:?}");
}

#[test]
fn the_acceleration_criterion_sets_every_step_where_it_is_the_smallest() {
    let cfg = SimulationConfig {
        dt_max: 10.0,
        acceleration_factor: 0.03,
        ..Default::default()
    };
    let (c, updates) = criteria(&[10.0], cfg);
    assert_eq!(c.acceleration, updates, "{c:?}");
}

/// Rings at 5 and 20 au: the outer ring's orbit-fraction step is 8 times the inner one's,
/// three levels up. Block steps let each ring take its own; global steps hold every outer
/// particle on the inner ring's step, and the count says so: half of all steps.
#[test]
fn global_steps_are_counted_as_held_by_the_level_limits() {
    let cfg = |stepping| SimulationConfig {
        dt_max: 10.0,
        stepping,
        ..Default::default()
    };
    let (block, _) = criteria(&[5.0, 20.0], cfg(TimeStepping::Block));
    assert_eq!(block.orbit_fraction, block.steps(), "{block:?}");
    assert_eq!(block.held_by_level_limits, 0, "{block:?}");
    let (global, updates) = criteria(&[5.0, 20.0], cfg(TimeStepping::Global));
    assert_eq!(global.orbit_fraction, updates, "{global:?}");
    // Every outer particle's step, the first included: 64 of the 128 particles in every
    // evaluation.
    assert_eq!(global.held_by_level_limits, updates / 2, "{global:?}");
}

/// With the pull substepped, no SPH force acts on test particles, so dt_max sets every SPH
/// step, and the orbit fraction sets the substeps: at r = 10, f_orb 2π/Ω ≈ 0.99 asks for
/// 10/2^4 = 0.625, so 16 substeps per block; at r = 40 (Ω eight times smaller), 7.9, so
/// 10/2^1 = 5, two substeps. The initial state and one block: 2 · 128 SPH updates, and
/// 64 · (16 + 2) substeps.
#[test]
fn substepped_the_orbit_fraction_sets_the_substeps_and_not_the_sph_step() {
    let cfg = SimulationConfig {
        dt_max: 10.0,
        point_mass_forces: PointMassForces::Substepped,
        ..Default::default()
    };
    let stats = run_rings(&[10.0, 40.0], cfg);
    let c = stats.step_criteria;
    assert_eq!(stats.particle_updates, 256, "{stats:?}");
    assert_eq!(c.dt_max, 256, "{c:?}");
    assert_eq!(c.orbit_fraction, 0, "{c:?}");
    assert_eq!(stats.point_mass_substeps, 64 * (16 + 2), "{stats:?}");
}

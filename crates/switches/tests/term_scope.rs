//! The scope of a switch's multiplier on whole simulations: Eq. (2) of the paper (the whole
//! Π_ij, the default) against the linear term only, with answers known without a run.
use sph_core::checkpoint::engine_digest;
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Kernel, Particles, Simulation, SimulationConfig};
use switches::SwitchConfig;
use switches::linear_only::LinearOnlyParams;

mod common;

fn linear_only(base: SwitchConfig) -> SwitchConfig {
    SwitchConfig::LinearOnly(LinearOnlyParams {
        base: Box::new(base),
    })
}

/// Rings 9 ≤ R ≤ 11 au on exact circular Keplerian orbits about 1 M_sun, with AV at α, β
/// and a uniform c.
fn kepler_ring(switch: &SwitchConfig, alpha: f64, beta: f64) -> Simulation<2> {
    let (pos, vel) = common::kepler_lattice(9.0, 21);
    let n = pos.len();
    let cfg = SimulationConfig {
        neighbours: 50.0,
        pressure: false,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.01 },
        alpha,
        beta,
        dt_max: 0.05,
        ..Default::default()
    };
    let p = Particles::new(pos, vel, vec![1e-6; n], 0.1).unwrap();
    Simulation::new(
        p,
        vec![PointMass::star(1.0)],
        cfg,
        switch.build::<2>(alpha).unwrap(),
    )
    .unwrap()
}

#[test]
fn nk_on_a_keplerian_ring_switches_both_terms_off_under_eq_2_and_not_in_the_linear_only_form() {
    // NK is exactly 0 on exact Keplerian velocities, so under Eq. (2) Π_ij = 0 on every pair
    // even with β = 2: the run is the α = 0, β = 0 one to the last bit. In the linear-only
    // form β μ² still acts on the shear's approaching pairs.
    let nk = SwitchConfig::Nk(Default::default());
    let mut eq2 = kepler_ring(&nk, 1.0, 2.0);
    let mut inviscid = kepler_ring(&SwitchConfig::None {}, 0.0, 0.0);
    let mut linear = kepler_ring(&linear_only(nk.clone()), 1.0, 2.0);
    assert!(eq2.particles.av_multiplier.iter().all(|&f| f == 0.0));
    for sim in [&mut eq2, &mut inviscid, &mut linear] {
        sim.advance_block().unwrap();
    }
    // (The state digest also hashes the multipliers, 0 against 1: compare the motion.)
    assert_eq!(eq2.particles.position, inviscid.particles.position);
    assert_eq!(eq2.particles.velocity, inviscid.particles.velocity);
    assert_eq!(eq2.particles.acceleration, inviscid.particles.acceleration);
    assert_eq!(eq2.stats().av_dissipated, 0.0);
    let heating = eq2.viscous_heating();
    assert!(
        heating
            .iter()
            .all(|h| h.linear == 0.0 && h.quadratic == 0.0)
    );
    // β μ² unswitched, on the same pairs: what the linear-only form dissipates.
    assert!(heating.iter().any(|h| h.quadratic_unswitched > 0.0));
    assert!(linear.stats().av_dissipated > 0.0);
    assert_ne!(linear.particles.velocity, inviscid.particles.velocity);
    let split = linear.viscous_heating();
    assert!(split.iter().all(|h| h.linear == 0.0));
    assert!(split.iter().any(|h| h.quadratic > 0.0));
}

#[test]
fn the_engine_digest_tells_the_two_scopes_apart_wherever_a_multiplier_is_below_one() {
    // A checkpoint is keyed by this digest: one written under the linear-only reading (the
    // engine's before Eq. 2 was its default) is refused by a B run under Eq. (2), and a run
    // without a switch (f = 1, so both readings are one) keeps its digest.
    let run = sph_core::SimulationConfig {
        kernel: Kernel::CubicSpline,
        ..Default::default()
    };
    let digest = |s: SwitchConfig| engine_digest::<2>(&run, s.build(1.0).unwrap());
    let b = SwitchConfig::Balsara(Default::default());
    assert_ne!(digest(b.clone()), digest(linear_only(b)));
    let none = SwitchConfig::None {};
    assert_eq!(digest(none.clone()), digest(linear_only(none)));
}

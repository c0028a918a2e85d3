//! The engine renumbers particles in spatial order at every block
//! (`SimulationConfig::spatial_reorder`). That must change nothing but the order of
//! round-off: a run with it and a run without it, matched particle by particle through
//! `Particles::id`, agree for every switch, including the two that keep per-particle state
//! (TDV's α_i, Cullen & Dehnen's α_i and α_loc,i), which must be renumbered with the particles.
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, TimeStepping, Vector};
use std::f64::consts::PI;
use switches::SwitchConfig;
use switches::cullen_dehnen::CullenDehnenParams;
use switches::nk::NkParams;
use switches::tdv::TdvParams;

mod common;

/// 1500 particles at random radii 9-11 au and azimuths in the first quadrant, Keplerian, in
/// random memory order (so that the first renumbering moves nearly every particle). The
/// density noise of random positions gives every switch a varied field to act on.
fn random_patch() -> (Vec<Vector<2>>, Vec<Vector<2>>) {
    let mut uniform = common::uniform_stream(0x9e37_79b9_7f4a_7c15);
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for _ in 0..1500 {
        let r = 9.0 + 2.0 * uniform();
        let phi = 0.5 * PI * uniform();
        let v = (1.0 / r).sqrt();
        pos.push(Vector::<2>::new(r * phi.cos(), r * phi.sin()));
        vel.push(Vector::<2>::new(-v * phi.sin(), v * phi.cos()));
    }
    (pos, vel)
}

/// Runs 3 blocks (block steps, pressure and AV on) and returns, ordered by particle id,
/// each particle's position, velocity and AV multiplier, and whether the final memory order
/// differs from the initial one.
fn run(switch: &SwitchConfig, reorder: bool) -> (Vec<(Vector<2>, Vector<2>, f64)>, bool) {
    let (pos, vel) = random_patch();
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1e-7; n], 0.1).unwrap();
    let period = 2.0 * PI * 10f64.powf(1.5);
    let cfg = SimulationConfig {
        neighbours: 20.0,
        pressure: true,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.01 },
        alpha: 1.0,
        beta: 2.0,
        stepping: TimeStepping::Block,
        dt_max: period / 64.0,
        max_levels: 10,
        spatial_reorder: reorder,
        ..Default::default()
    };
    let mut sim = Simulation::new(
        p,
        vec![PointMass::star(1.0)],
        cfg,
        switch.build::<2>(1.0).unwrap(),
    )
    .unwrap();
    for _ in 0..3 {
        sim.advance_block().unwrap();
    }
    let p = &sim.particles;
    let mut rows = vec![(Vector::zeros(), Vector::zeros(), 0.0); n];
    for i in 0..n {
        rows[p.id[i] as usize] = (p.position[i], p.velocity[i], p.av_multiplier[i]);
    }
    let renumbered = p.id.iter().enumerate().any(|(k, &id)| id as usize != k);
    (rows, renumbered)
}

#[test]
fn renumbering_particles_changes_only_round_off_for_every_switch() {
    let switches = [
        SwitchConfig::None {},
        SwitchConfig::Balsara(Default::default()),
        SwitchConfig::Tdv(TdvParams::default()),
        SwitchConfig::Nk(NkParams::default()),
        SwitchConfig::CullenDehnen(CullenDehnenParams::default()),
        SwitchConfig::Sphenix(Default::default()),
        SwitchConfig::Gasoline2(Default::default()),
        SwitchConfig::Reconstruction(Default::default()),
        SwitchConfig::DiscForm(Default::default()),
        SwitchConfig::ChenNixon(Default::default()),
    ];
    for switch in &switches {
        let (reordered, renumbered) = run(switch, true);
        let (plain, kept) = run(switch, false);
        assert!(
            renumbered,
            "{}: the reordering run kept its order",
            switch.label()
        );
        assert!(!kept, "{}: the plain run was renumbered", switch.label());
        // Differences of summation order start at 1e-16 relative and grow through some
        // hundred substeps of a noisy flow; a switch whose state were not renumbered
        // would give its particles each other's α, an O(0.1) change in f.
        let (mut dx, mut dv, mut df) = (0.0_f64, 0.0_f64, 0.0_f64);
        for (a, b) in reordered.iter().zip(&plain) {
            dx = dx.max((a.0 - b.0).norm() / 10.0);
            dv = dv.max((a.1 - b.1).norm() / (0.1_f64).sqrt());
            df = df.max((a.2 - b.2).abs());
        }
        eprintln!(
            "{}: max relative difference, position {dx:.1e}, velocity {dv:.1e}, AV multiplier {df:.1e}",
            switch.label()
        );
        assert!(
            dx < 1e-10 && dv < 1e-10 && df < 1e-8,
            "{}: position {dx:e}, velocity {dv:e}, multiplier {df:e}",
            switch.label()
        );
    }
}

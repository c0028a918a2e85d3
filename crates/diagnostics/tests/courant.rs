//! The Courant budget against the engine's own choice of step: on a sheared lattice the
//! engine's block level of every particle must be the one its step C_cour h/(c + β a)
//! rounds down to, with a taken over the engine's neighbour lists.
use diagnostics::courant::courant_rates;
use sph_core::eos::SoundSpeed;
use sph_core::{Particles, Simulation, SimulationConfig, Vector};

#[test]
fn the_engine_steps_at_the_budget_rounded_down_to_its_level() {
    // A 24 × 24 lattice of spacing 1 in a plane shear v_y = s x, sound speed 1: the approach
    // (about |s| h) and the sound speed ask for comparable rates, and the acceleration
    // criterion (AV forces ~ s² h, C_acc sqrt(h/a) ~ 0.3/s) asks for longer steps.
    let n = 24;
    let position: Vec<Vector<2>> = (0..n * n)
        .map(|k| Vector::<2>::new(f64::from(k % n), f64::from(k / n)))
        .collect();
    let shear = 1.0;
    let velocity: Vec<Vector<2>> = position
        .iter()
        .map(|x| Vector::<2>::new(0.0, shear * x[0]))
        .collect();
    let particles = Particles::new(position, velocity, vec![1.0; (n * n) as usize], 1.2).unwrap();
    let config = SimulationConfig {
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        alpha: 1.0,
        beta: 2.0,
        dt_max: 8.0,
        spatial_reorder: false,
        ..Default::default()
    };
    let sim = Simulation::new(
        particles,
        Vec::new(),
        config.clone(),
        Box::new(sph_core::switch::NoSwitch),
    )
    .unwrap();
    let p = sim.switch_context().particles;
    let rates = courant_rates(
        &p.position,
        &p.velocity,
        &p.smoothing_length,
        sim.neighbour_lists(),
        &p.sound_speed,
        config.beta,
        config.courant,
    );
    let mut approaching = 0;
    for (i, r) in rates.iter().enumerate() {
        let step = 1.0 / r.rate();
        let level_step = config.dt_max / f64::from(1u32 << sim.levels()[i]);
        assert!(
            level_step <= step * (1.0 + 1e-12) && step < 2.0 * level_step * (1.0 + 1e-12),
            "particle {i}: budget step {step}, engine's level step {level_step} ({r:?})"
        );
        if r.approach_rate > 0.5 * r.sound_rate {
            approaching += 1;
        }
    }
    // The shear's part is a real share of the budget, not a rounding of the sound speed's.
    assert!(
        approaching > rates.len() / 2,
        "{approaching} of {}",
        rates.len()
    );
}

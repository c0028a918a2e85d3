//! Each switch on velocity fields whose answer is known without the paper.
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, Vector};
use switches::SwitchConfig;
use switches::nk::{NkParams, Perpendicularity};
use switches::tdv::TdvParams;

mod common;

/// Concentric rings 8 ≤ R ≤ 12 au on exact circular Keplerian orbits about 1 M_sun.
fn kepler_lattice() -> (Vec<Vector<2>>, Vec<Vector<2>>) {
    common::kepler_lattice(8.0, 41)
}

/// A square lattice patch around (10, 0) au converging on its centre: v = −k (r − r₀).
fn converging_patch() -> (Vec<Vector<2>>, Vec<Vector<2>>) {
    let centre = Vector::<2>::new(10.0, 0.0);
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for a in -15..=15 {
        for b in -15..=15 {
            let x = centre + Vector::<2>::new(a as f64, b as f64) * 0.05;
            pos.push(x);
            vel.push(-(x - centre) * 0.01);
        }
    }
    (pos, vel)
}

/// Multipliers (f_i) after the initial force computation.
fn multipliers(
    pos: Vec<Vector<2>>,
    vel: Vec<Vector<2>>,
    switch: SwitchConfig,
    star: bool,
) -> (Vec<Vector<2>>, Vec<f64>) {
    let sim = simulation(pos.clone(), vel, switch, star);
    (pos, sim.particles.av_multiplier.clone())
}

/// The particles after the initial force computation (no pressure, c = 0, α = 1, β = 0,
/// about a 1 M_sun star if `star`).
fn simulation(
    pos: Vec<Vector<2>>,
    vel: Vec<Vector<2>>,
    switch: SwitchConfig,
    star: bool,
) -> Simulation<2> {
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1e-6; n], 0.1).unwrap();
    let cfg = SimulationConfig {
        neighbours: 50.0,
        pressure: false,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.0 },
        alpha: 1.0,
        beta: 0.0,
        ..Default::default()
    };
    let masses = if star {
        vec![PointMass::star(1.0)]
    } else {
        vec![]
    };
    Simulation::new(p, masses, cfg, switch.build::<2>(1.0).unwrap()).unwrap()
}

fn mean_where(pos: &[Vector<2>], f: &[f64], keep: impl Fn(&Vector<2>) -> bool) -> f64 {
    let v: Vec<f64> = pos
        .iter()
        .zip(f)
        .filter(|(x, _)| keep(x))
        .map(|(_, &f)| f)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn keplerian_lattice_gives_nk_zero_and_small_b() {
    let interior = |x: &Vector<2>| (x.norm() - 10.0).abs() < 1.3;
    let (pos, vel) = kepler_lattice();
    let (_, nk) = multipliers(
        pos.clone(),
        vel.clone(),
        SwitchConfig::Nk(NkParams::default()),
        true,
    );
    // Exact Keplerian velocities: r·v = 0 and v²r = GM to round-off, far inside ε = 0.03.
    assert!(nk.iter().all(|&f| f == 0.0), "NK must be exactly zero");
    let (_, b) = multipliers(
        pos.clone(),
        vel.clone(),
        SwitchConfig::Balsara(Default::default()),
        true,
    );
    let mean_b = mean_where(&pos, &b, interior);
    // On an ordered lattice the Poisson noise that gives B ≈ 0.1 on random discs is absent.
    assert!(mean_b < 0.05, "mean B on a Keplerian lattice = {mean_b}");
    let (_, cd) = multipliers(
        pos.clone(),
        vel,
        SwitchConfig::CullenDehnen(Default::default()),
        true,
    );
    let mean_cd = mean_where(&pos, &cd, interior);
    assert!(
        mean_cd < 0.05,
        "mean CD10 α on a Keplerian lattice = {mean_cd}"
    );
}

#[test]
fn uniform_convergence_turns_every_switch_on() {
    let centre = Vector::<2>::new(10.0, 0.0);
    let inner = |x: &Vector<2>| (x - centre).abs().max() < 0.45;
    let (pos, vel) = converging_patch();
    let (_, b) = multipliers(
        pos.clone(),
        vel.clone(),
        SwitchConfig::Balsara(Default::default()),
        false,
    );
    // curl v = 0, so B = |div|/|div| = 1 up to round-off and the lattice's tiny curl error.
    let mb = mean_where(&pos, &b, inner);
    assert!(mb > 0.99, "B in uniform convergence = {mb}");
    for reading in [Perpendicularity::AsWritten, Perpendicularity::Absolute] {
        let params = NkParams {
            perpendicularity: reading,
            ..Default::default()
        };
        let (_, nk) = multipliers(pos.clone(), vel.clone(), SwitchConfig::Nk(params), false);
        let m = mean_where(&pos, &nk, inner);
        assert!(m > 0.9, "NK ({reading:?}) in uniform convergence = {m}");
    }
    // CD10: Ḋ = −tr(V²) = −2k² and v_sig = k r_max (c = 0) with r_max the farthest
    // neighbour, x = r_max/2h < 1; so α_loc = α_max·2k²/(x²k² + 2k²) = 4/(2 + x²). The
    // outermost neighbours of a 50-neighbour lattice lie at 0.8 < x < 1: 4/3 < α < 1.52.
    let (_, cd) = multipliers(
        pos.clone(),
        vel,
        SwitchConfig::CullenDehnen(Default::default()),
        false,
    );
    let mc = mean_where(&pos, &cd, inner);
    assert!(
        mc > 4.0 / 3.0 && mc < 1.52,
        "CD10 α in uniform convergence = {mc}"
    );
}

#[test]
fn tdv_alpha_relaxes_to_the_floor_with_e_folding_time_tau() {
    // A lattice at rest without pressure: ∇·v = 0 exactly, so α_i(t) = α* + (α₀ − α*) e^{−t/τ},
    // τ = h/(C₁ c). The update is an exact exponential, so the only error comes from h,
    // which the Newton solve re-converges each step to a relative 1e-6: that moves
    // (α − α*)·t/τ ≈ 0.35 by at most 0.35e-6.
    let mut pos = Vec::new();
    for a in 0..20 {
        for b in 0..20 {
            pos.push(Vector::<2>::new(a as f64, b as f64));
        }
    }
    let n = pos.len();
    let p = Particles::new(pos, vec![Vector::<2>::zeros(); n], vec![1.0; n], 1.0).unwrap();
    let cfg = SimulationConfig {
        neighbours: 50.0,
        pressure: false,
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        alpha: 1.0,
        beta: 0.0,
        dt_max: 1.0,
        ..Default::default()
    };
    let params = TdvParams {
        alpha_floor: 0.1,
        decay_constant: 0.2,
        rosswog_factor: false,
        initial_alpha: Some(1.0),
    };
    let mut sim = Simulation::new(
        p,
        vec![],
        cfg,
        SwitchConfig::Tdv(params).build::<2>(1.0).unwrap(),
    )
    .unwrap();
    for _ in 0..10 {
        sim.advance_block().unwrap();
    }
    let t = sim.time();
    for i in 0..n {
        let tau = sim.particles.smoothing_length[i] / (0.2 * 1.0);
        let expected = 0.1 + 0.9 * (-t / tau).exp();
        let got = sim.particles.av_multiplier[i];
        assert!(
            (got - expected).abs() < 5e-7,
            "particle {i}: α = {got}, expected {expected}"
        );
    }
}

#[test]
fn out_of_range_switch_parameters_are_errors() {
    let bad = SwitchConfig::Nk(NkParams {
        epsilon: 1.5,
        ..Default::default()
    });
    let err = bad.validate().unwrap_err().to_string();
    assert!(err.contains("epsilon") && err.contains("(0, 1)"), "{err}");
    let bad = SwitchConfig::Tdv(TdvParams {
        decay_constant: 0.0,
        ..Default::default()
    });
    assert!(bad.build::<2>(1.0).is_err());
}

/// Reconstruction removes the AV of a linear velocity field exactly (the linearly exact
/// gradient is exact there, even at the patch's edge), and leaves most of it where the
/// field is not linear on the kernel scale: the Keplerian lattice's shear is nearly linear
/// across 2h, so only a small part survives there.
#[test]
fn reconstruction_leaves_no_av_in_a_linear_field_and_little_in_keplerian_shear() {
    use switches::reconstruction::{ReconstructionParams, surviving_fraction};
    let run = |pos: Vec<Vector<2>>, vel: Vec<Vector<2>>, star: bool| {
        let n = pos.len();
        let switch = SwitchConfig::Reconstruction(ReconstructionParams::default());
        let sim = simulation(pos.clone(), vel, switch, star);
        let ctx = sim.switch_context();
        // Damping of close pairs off: the limiter alone decides.
        let params = ReconstructionParams {
            damp_close_pairs: false,
            ..Default::default()
        };
        let f: Vec<f64> = (0..n)
            .map(|i| surviving_fraction(&ctx, i, &params))
            .collect();
        (pos, f)
    };
    let (pos, vel) = converging_patch();
    let (_, f) = run(pos, vel, false);
    let worst = f.iter().fold(0.0_f64, |a, &b| a.max(b));
    assert!(worst < 1e-9, "a linear field keeps {worst} of its AV");
    let (pos, vel) = kepler_lattice();
    let (pos, f) = run(pos, vel, true);
    let interior = mean_where(&pos, &f, |x| (x.norm() - 10.0).abs() < 1.3);
    assert!(interior < 0.1, "Keplerian shear keeps {interior} of its AV");
}

/// On a linear velocity field v = A (x − x₀) the exact gradient is A at every particle,
/// whatever the disorder and at the patch's edge too, so B-exact is
/// |tr A| / (|tr A| + |A₁₀ − A₀₁|) to round-off everywhere (c = 0: no small term). The
/// kernel estimate is not linearly exact: B on the same particles misses it by far more
/// at the edge, which is what tells the two switches apart.
#[test]
fn balsara_on_the_exact_gradient_is_exact_on_a_linear_field() {
    let a = [[0.013, -0.021], [0.034, 0.006]];
    let centre = Vector::<2>::new(10.0, 0.0);
    // A jitter of up to 0.4 of the spacing.
    let mut uniform = common::uniform_stream(11);
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for i in -12..=12 {
        for j in -12..=12 {
            let jitter = Vector::<2>::new(uniform() - 0.5, uniform() - 0.5) * 0.02;
            let x = centre + Vector::<2>::new(i as f64, j as f64) * 0.05 + jitter;
            let r = x - centre;
            pos.push(x);
            vel.push(Vector::<2>::new(
                a[0][0] * r[0] + a[0][1] * r[1],
                a[1][0] * r[0] + a[1][1] * r[1],
            ));
        }
    }
    let div = a[0][0] + a[1][1];
    let curl = a[1][0] - a[0][1];
    let expected = div.abs() / (div.abs() + curl.abs());
    let exact = parse_switch(r#"{ kind = "balsara_exact" }"#);
    let (_, f) = multipliers(pos.clone(), vel.clone(), exact, false);
    let worst = f.iter().map(|f| (f - expected).abs()).fold(0.0, f64::max);
    eprintln!("B-exact worst {worst:.3e}, expected {expected:.6}");
    assert!(worst < 1e-10, "B-exact off by {worst:.3e} from {expected}");
    let (_, kernel) = multipliers(pos, vel, parse_switch(r#"{ kind = "balsara" }"#), false);
    let kernel_worst = kernel
        .iter()
        .map(|f| (f - expected).abs())
        .fold(0.0, f64::max);
    eprintln!("B (kernel) worst {kernel_worst:.3e}");
    assert!(
        kernel_worst > 1e-3,
        "the kernel estimate's B is off by only {kernel_worst:.3e}"
    );
}

/// A switch as an experiment file writes it (`switch = { kind = ... }`).
fn parse_switch(text: &str) -> SwitchConfig {
    #[derive(serde::Deserialize)]
    struct Holder {
        switch: SwitchConfig,
    }
    toml::from_str::<Holder>(&format!("switch = {text}"))
        .expect("a valid switch")
        .switch
}

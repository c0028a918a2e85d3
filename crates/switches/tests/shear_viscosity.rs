//! The disc form's shear viscosity against its continuum value, in 2D and 3D.
//!
//! With the linear term on every pair, Π_ij = −α c h v_ij·r_ij/(ρ (r² + ε h²)), the SPH sum
//! tends for a smooth flow to a Navier-Stokes shear viscosity ν = α c h/(2(D + 2)): 1/8 in 2D
//! (Murray 1996) and 1/10 in 3D (Lodato & Price 2010, their Eq. 7), whatever the kernel. The
//! radial integral that carries the kernel, ∫ r^D W'(r) dr, is −D ∫ r^(D−1) W dr, fixed by
//! the kernel's normalisation. The engine's softening ε = 0.01 lowers the close pairs'
//! weight by r²/(r² + ε h²), so the value the engine should reach is
//! ν = α c h/(2(D + 2)) · ∫ r^(D+2) W'/(r² + ε h²) dr / ∫ r^D W' dr.
//!
//! The Monaghan-Gingold form acts on approaching pairs only. In a shear flow v_x(y) the
//! pair's v_ij·r_ij is S r_x r_y (S = ∂v_x/∂y): the shear stress ∝ ∫ (r_x r_y)² f(r) over the
//! pairs with S r_x r_y < 0, and r_x → −r_x maps them onto the receding ones, so exactly half
//! of the integral: ν = α c h/(4(D + 2)), 1/20 in 3D. (The stresses σ_xx and σ_yy this form
//! adds go as |S| and push along y, not x.)
//!
//! The flow is v_x = V sin(k y) on a periodic lattice (∇·v = 0, so no bulk term, and
//! ∇²v_x = −k² v_x): the AV acceleration must be a_x = −ν k² v_x.

use sph_core::eos::SoundSpeed;
use sph_core::kernel::Kernel;
use sph_core::{Particles, Simulation, SimulationConfig, Vector};
use switches::disc_form::DiscForm;
use switches::none::NoSwitch;

/// ν/(α c h̄) from the engine's accelerations on a lattice of `side`^D particles, spacing 1,
/// `neighbours` inside 2h; and the continuum value with the engine's softening.
fn measured_and_continuum<const D: usize>(side: usize, neighbours: f64) -> (f64, f64) {
    measured_and_continuum_with::<D>(side, neighbours, Box::new(DiscForm), 1.0)
}

/// As [`measured_and_continuum`], for `switch` whose pair term acts on `share` of the pairs of
/// a shear flow (the continuum value is scaled by it).
fn measured_and_continuum_with<const D: usize>(
    side: usize,
    neighbours: f64,
    switch: Box<dyn sph_core::switch::ViscositySwitch<D>>,
    share: f64,
) -> (f64, f64) {
    let l = side as f64;
    let k = 2.0 * std::f64::consts::PI / l;
    let speed = 1e-3;
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for index in 0..side.pow(D as u32) {
        let mut x = Vector::<D>::zeros();
        let mut rest = index;
        for d in 0..D {
            x[d] = (rest % side) as f64 + 0.5;
            rest /= side;
        }
        let mut v = Vector::<D>::zeros();
        v[0] = speed * (k * x[1]).sin();
        pos.push(x);
        vel.push(v);
    }
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1.0; n], 1.2).unwrap();
    let config = SimulationConfig {
        neighbours,
        pressure: false,
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        alpha: 1.0,
        beta: 0.0,
        periodic_box: Some((vec![0.0; D], vec![l; D])),
        h_tolerance: 1e-8,
        ..Default::default()
    };
    let sim = Simulation::new(p, vec![], config, switch).unwrap();
    let p = &sim.particles;
    // a_x = −ν k² v_x by least squares over every particle.
    let (mut av, mut vv) = (0.0, 0.0);
    for (a, v) in p.acceleration.iter().zip(&p.velocity) {
        av += a[0] * v[0];
        vv += v[0] * v[0];
    }
    let nu = -av / (k * k * vv);
    let h = p.smoothing_length.iter().sum::<f64>() / n as f64;
    let measured = nu / h;
    // The continuum coefficient with the softening, by the midpoint rule on the support.
    let support = 2.0 * h;
    let steps = 200_000;
    let (mut soft, mut plain) = (0.0, 0.0);
    for s in 0..steps {
        let r = (s as f64 + 0.5) * support / steps as f64;
        let dw = Kernel::CubicSpline.derivative::<D>(r, h);
        plain += r.powi(D as i32) * dw;
        soft += r.powi(D as i32 + 2) * dw / (r * r + 0.01 * h * h);
    }
    let continuum = share * soft / plain / (2.0 * (D as f64 + 2.0));
    (measured, continuum)
}

// On a lattice the sum approaches the integral as h grows against the spacing. At Phantom's
// hfact 1.2 in 3D (58 neighbours, h = 1.2 spacings) the cubic lattice's sum gives 0.085, 15 %
// below the continuum (2D at 50 neighbours, h = 2 spacings: 2.4 % below); with 200
// neighbours (h = 1.8 spacings) the shortfall is under 2 %. What remains there is mostly the
// finite wavelength, which lowers ν by about k² ⟨r_y⁴⟩/(12 ⟨r_y²⟩), 1-2 % at kh ≈ 0.4: 3 %
// holds it. The softening's effect itself (1 %) is in the continuum value.

#[test]
fn the_disc_form_tends_to_a_shear_viscosity_of_alpha_c_h_over_ten_in_3d() {
    let ratios: Vec<f64> = [57.9, 113.0, 200.0]
        .iter()
        .map(|&nb| {
            let (measured, continuum) = measured_and_continuum::<3>(32, nb);
            assert!((continuum - 0.1).abs() < 0.002, "{continuum}");
            measured / continuum
        })
        .collect();
    assert!(
        ratios.windows(2).all(|w| w[1] > w[0]),
        "the lattice sum does not approach the integral: {ratios:?}"
    );
    assert!((ratios[2] - 1.0).abs() < 0.03, "{ratios:?}");
}

#[test]
fn the_disc_form_tends_to_a_shear_viscosity_of_alpha_c_h_over_eight_in_2d() {
    let ratios: Vec<f64> = [20.0, 50.0, 80.0]
        .iter()
        .map(|&nb| {
            let (measured, continuum) = measured_and_continuum::<2>(96, nb);
            assert!((continuum - 0.125).abs() < 0.0025, "{continuum}");
            measured / continuum
        })
        .collect();
    assert!(
        ratios.windows(2).all(|w| w[1] > w[0]),
        "the lattice sum does not approach the integral: {ratios:?}"
    );
    assert!((ratios[2] - 1.0).abs() < 0.03, "{ratios:?}");
}

#[test]
fn the_standard_form_tends_to_half_the_disc_form_s_shear_viscosity() {
    let (measured, continuum) =
        measured_and_continuum_with::<3>(32, 200.0, Box::new(NoSwitch), 0.5);
    assert!(
        (measured / continuum - 1.0).abs() < 0.03,
        "3D: ν/(α c h) = {measured}, continuum {continuum} (1/20 without softening)"
    );
    let (measured, continuum) = measured_and_continuum_with::<2>(96, 80.0, Box::new(NoSwitch), 0.5);
    assert!(
        (measured / continuum - 1.0).abs() < 0.03,
        "2D: ν/(α c h) = {measured}, continuum {continuum} (1/16 without softening)"
    );
}

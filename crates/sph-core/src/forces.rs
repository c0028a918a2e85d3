//! Hydrodynamic accelerations: pressure (grad-h form) and Monaghan-Gingold artificial viscosity.
//!
//! a_i = −Σ_j m_j [ P_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + P_j/(Ω_j ρ_j²) ∇_i W_ij(h_j) + Π_ij ∇_i W̄_ij ]
//! with ∇W̄_ij = ½ [∇W_ij(h_i) + ∇W_ij(h_j)] and, for approaching pairs (v_ij·r_ij < 0),
//! Π_ij = (−ᾱ_ij c̄_ij μ_ij + β μ_ij²)/ρ̄_ij, μ_ij = h̄_ij v_ij·r_ij/(r_ij² + 0.01 h̄_ij²)
//! (Monaghan & Gingold 1983; Monaghan 1992), ᾱ_ij = α (f_i + f_j)/2 from the switch.
//! The AV heating rate du_i/dt = ½ Σ_j m_j Π_ij v_ij·∇_i W̄_ij is returned even for an
//! isothermal gas, so the energy AV dissipates can be reported.
//! Each pair term is antisymmetric in i and j, so Σ m_i a_i = 0 to round-off.

use crate::Vector;
use crate::boundary::Domain;
use crate::kernel::{Kernel, ScaledKernel};
use crate::particles::NeighbourView;

/// AV parameters.
#[derive(Debug, Clone, Copy)]
pub struct Viscosity {
    pub alpha: f64,
    pub beta: f64,
}

/// Result of the force loop for one particle.
#[derive(Debug, Clone, Copy)]
pub struct HydroForce<const D: usize> {
    pub acceleration: Vector<D>,
    pub av_heating: f64,
    /// max_j [c_i + c_j − 3 min(0, v_ij·r̂_ij)] (Monaghan 1997), for the Courant condition.
    pub signal_speed: f64,
}

/// Hydro acceleration of particle `i` over its symmetric neighbour list.
pub fn hydro_force<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    let (p, velocity) = (view.particles, view.velocity);
    let xi = p.position[i];
    let vi = velocity[i];
    let hi = p.smoothing_length[i];
    let rho_i = p.density[i];
    let ci = p.sound_speed[i];
    let pi_term = view.factors[i].pressure_term;
    let fi = p.av_multiplier[i];
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    let mut acc = Vector::<D>::zeros();
    let mut heat = 0.0;
    let mut vsig = 2.0 * ci;
    for &jj in neighbours {
        let j = jj as usize;
        let rij = domain.separation(&xi, &p.position[j]);
        let r2 = rij.norm_squared();
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let factors_j = view.factors[j];
        let hj = factors_j.smoothing_length;
        let dwi = kernel_i.derivative(r);
        let dwj = ScaledKernel::<D>::with_inverse_h(kernel, factors_j.inverse_h).derivative(r);
        let rho_j = factors_j.density;
        let mut scalar = pi_term * dwi + factors_j.pressure_term * dwj;
        let vij = vi - velocity[j];
        let vr = vij.dot(&rij);
        let cj = factors_j.sound_speed;
        let approach = vr * inv_r;
        vsig = vsig.max(ci + cj - 3.0 * approach.min(0.0));
        // Π_ij is evaluated for every pair and kept only for approaching ones: whether a
        // neighbour approaches is a coin toss, and a select costs less than a mispredicted
        // branch.
        let alpha_ij = visc.alpha * 0.5 * (fi + factors_j.av_multiplier);
        let hbar = 0.5 * (hi + hj);
        let mu = hbar * vr / (r2 + 0.01 * hbar * hbar);
        let cbar = 0.5 * (ci + cj);
        let rhobar = 0.5 * (rho_i + rho_j);
        let pi_ij = (-alpha_ij * cbar * mu + visc.beta * mu * mu) / rhobar;
        let dw_bar = 0.5 * (dwi + dwj);
        let viscous = vr < 0.0 && (alpha_ij > 0.0 || visc.beta > 0.0);
        let m_j = factors_j.mass;
        scalar = select(viscous, scalar + pi_ij * dw_bar, scalar);
        heat = select(viscous, heat + 0.5 * m_j * pi_ij * dw_bar * approach, heat);
        acc -= (m_j * scalar * inv_r) * rij;
    }
    HydroForce {
        acceleration: acc,
        av_heating: heat,
        signal_speed: vsig,
    }
}

/// `if take_first { a } else { b }` for values already computed: a select, not a jump.
#[inline(always)]
fn select(take_first: bool, a: f64, b: f64) -> f64 {
    f64::from_bits(if take_first { a.to_bits() } else { b.to_bits() })
}

//! The AV heating of a particle split by the term it comes from: a diagnostic of which term
//! does the work.

use super::Viscosity;
use super::pair_form::{SignalSpeedHalves, ViscosityTerms, reconstruction_correction};
use crate::boundary::Domain;
use crate::kernel::{Kernel, ScaledKernel};
use crate::particles::NeighbourView;

/// Particle i's AV heating rate du_i/dt = ½ Σ_j m_j Π_ij v_ij·∇_i W̄_ij split by the term of
/// Π_ij it comes from, to show which term does the work.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ViscousHeating {
    /// From −ᾱ_ij c̄_ij μ_ij/ρ̄_ij.
    pub linear: f64,
    /// From β_ij μ_ij²/ρ̄_ij, as the run's form sets β_ij.
    pub quadratic: f64,
    /// From β μ_ij²/ρ̄_ij with the switch off that term (f̄_ij = 1, the linear-only form):
    /// what the quadratic term would dissipate on the same pairs without Eq. (2).
    pub quadratic_unswitched: f64,
}

/// [`ViscousHeating`] of particle `i`: the pair terms of [`super::hydro_force`], one at a time (a
/// diagnostic, not the force loop, which sums the two terms in one Π_ij; the parts add up to
/// its `av_heating` to round-off).
pub fn viscous_heating_terms<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> ViscousHeating {
    let (p, velocity) = (view.particles, view.velocity);
    let (xi, vi, hi, rho_i, ci, fi) = (
        p.position[i],
        velocity[i],
        p.smoothing_length[i],
        p.density[i],
        p.sound_speed[i],
        p.av_multiplier[i],
    );
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    let mut out = ViscousHeating::default();
    for &jj in neighbours {
        let j = jj as usize;
        let rij = domain.separation(&xi, &p.position[j]);
        let r2 = rij.norm_squared();
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let fj = view.factors[j];
        let dw_bar = 0.5
            * (kernel_i.derivative(r)
                + ScaledKernel::<D>::with_inverse_h(kernel, fj.inverse_h).derivative(r));
        let vr = (vi - velocity[j]).dot(&rij);
        let vr_av = match visc.form.reconstruction {
            Some(rec) => vr - reconstruction_correction(&rec, view, i, j, &rij),
            None => vr,
        };
        let approaching = vr_av < 0.0;
        if !(approaching || visc.form.receding_pairs) {
            continue;
        }
        if visc.form.terms == ViscosityTerms::SignalSpeed {
            // m_j q_i/ρ_i² ∇_i W_ij(h_i)/Ω_i · v_ij, term by term ([`SignalSpeedHalves`]).
            let inv_r = 1.0 / r;
            let approach = vr_av * inv_r;
            let weight = fj.mass * kernel_i.derivative(r) / p.omega[i] * vr * inv_r;
            // One particle's half with only the linear term (β = 0) or only the quadratic (α = 0).
            let half = |alpha: f64, beta: f64| {
                let h = SignalSpeedHalves {
                    alpha,
                    beta,
                    linear_term_only: true,
                    disc_form: visc.form.receding_pairs,
                };
                h.q_over_rho2(fi, ci, hi, rho_i, approach, inv_r)
            };
            out.linear += weight * half(visc.alpha, 0.0);
            if approaching {
                let beta_i = if visc.form.linear_term_only {
                    visc.beta
                } else {
                    visc.beta * fi
                };
                out.quadratic += weight * half(0.0, beta_i);
                out.quadratic_unswitched += weight * half(0.0, visc.beta);
            }
            continue;
        }
        let f_ij = 0.5 * (fi + fj.av_multiplier);
        let beta_ij = if visc.form.linear_term_only {
            visc.beta
        } else {
            visc.beta * f_ij
        };
        let hbar = 0.5 * (hi + fj.smoothing_length);
        let mu = hbar * vr_av / (r2 + 0.01 * hbar * hbar);
        let rhobar = 0.5 * (rho_i + fj.density);
        // ½ m_j (Π term) ∇_i W̄_ij·v_ij, with ∇_i W̄_ij·v_ij = dW̄/dr v_ij·r_ij/r.
        let weight = 0.5 * fj.mass * dw_bar * vr / r / rhobar;
        out.linear += weight * (-visc.alpha * f_ij * 0.5 * (ci + fj.sound_speed) * mu);
        if approaching {
            out.quadratic += weight * beta_ij * mu * mu;
            out.quadratic_unswitched += weight * visc.beta * mu * mu;
        }
    }
    out
}

//! The Cullen & Dehnen (2010, MNRAS 408, 669) switch.
//!
//! With the linearly exact gradient V_i (sph-core `gradients`), ∇·v_i = tr V_i and
//! Ḋ_i = d(∇·v)/dt = tr(∇a_i) − tr(V_i²):
//! - shear limiter ξ_i = |2(1−R_i)⁴ ∇·v_i|² / (|2(1−R_i)⁴ ∇·v_i|² + tr(S_i S_iᵀ)), S_i the
//!   traceless symmetric part of V_i, R_i = ρ_i⁻¹ Σ_j sign(∇·v_j) m_j W_ij;
//! - A_i = ξ_i max(−Ḋ_i, 0), α_loc,i = α_max A_i / (v_sig,i²/H_i² + A_i), H_i = 2h_i the
//!   kernel support (CD10 write h for the support radius);
//! - α_i jumps up to α_loc when α_loc > α_i, otherwise decays towards it,
//!   α_i ← α_loc + (α_i − α_loc) e^{−Δt/τ_i}, τ_i = H_i/(2ℓ v_sig,i);
//! - v_sig,i = max_j [c̄_ij − min(0, v_ij·r̂_ij)].
//!
//! The multiplier is f_i = α_i/α with α the experiment's α. It scales the whole Π_ij, so
//! β_ij = 2ᾱ_ij for α = 1, β = 2, Cullen & Dehnen's β = 2α_i (the paper's Eq. 2).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::Kernel;
use sph_core::Matrix;
use sph_core::error::SphError;
use sph_core::particles::divergence;
use sph_core::particles::reindex_by;
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// Parameters of the Cullen-Dehnen switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CullenDehnenParams {
    pub alpha_max: f64,
    pub alpha_min: f64,
    /// ℓ in the decay time τ = H/(2ℓ v_sig).
    pub decay_length: f64,
    /// Kernel used for R_i (should match the run's kernel).
    pub kernel: Kernel,
}

impl Default for CullenDehnenParams {
    fn default() -> Self {
        Self {
            alpha_max: 2.0,
            alpha_min: 0.0,
            decay_length: 0.05,
            kernel: Kernel::CubicSpline,
        }
    }
}

impl CullenDehnenParams {
    pub fn validate(&self) -> Result<(), SphError> {
        crate::validate_alpha_bounds(self.alpha_max, self.alpha_min, self.decay_length)
    }
}

/// The shear limiter ξ of one particle.
pub fn limiter<const D: usize>(gradient: &Matrix<D>, r: f64) -> f64 {
    let div = divergence(gradient);
    let sym = 0.5 * (gradient + gradient.transpose());
    let shear = sym - Matrix::<D>::identity() * (div / D as f64);
    let s2 = (shear * shear.transpose()).trace();
    let t = 2.0 * (1.0 - r).powi(4) * div;
    let t2 = t * t;
    if t2 + s2 > 0.0 { t2 / (t2 + s2) } else { 0.0 }
}

/// α_loc,i and v_sig,i of particle `i` (pure: reads the context only).
pub fn local_alpha<const D: usize>(
    ctx: &SwitchContext<'_, D>,
    i: usize,
    prm: &CullenDehnenParams,
) -> (f64, f64) {
    let p = ctx.particles;
    let v = &p.velocity_gradient_exact[i];
    let xi = p.position[i];
    let hi = p.smoothing_length[i];
    let vel_i = ctx.velocity[i];
    let sign = |j: usize| divergence(&p.velocity_gradient_exact[j]).signum();
    let mut r_sum = sign(i) * p.mass[i] * prm.kernel.value::<D>(0.0, hi);
    let mut vsig: f64 = p.sound_speed[i];
    for &jj in &ctx.neighbours[i] {
        let j = jj as usize;
        let rij = ctx.domain.separation(&xi, &p.position[j]);
        let r = rij.norm();
        r_sum += sign(j) * p.mass[j] * prm.kernel.value::<D>(r, hi);
        let c = (p.sound_speed[i], p.sound_speed[j]);
        vsig = vsig.max(crate::pair_signal_speed(
            c,
            &(vel_i - ctx.velocity[j]),
            &rij,
            r,
        ));
    }
    let big_r = r_sum / p.density[i];
    let xi_lim = limiter(v, big_r);
    let ddiv_dt = p.acceleration_gradient_exact[i].trace() - (v * v).trace();
    let a = xi_lim * (-ddiv_dt).max(0.0);
    let support = 2.0 * hi;
    let vsig2 = vsig * vsig / (support * support);
    let alpha_loc = if a + vsig2 > 0.0 {
        prm.alpha_max * a / (vsig2 + a)
    } else {
        0.0
    };
    (alpha_loc, vsig)
}

/// The switch, holding α_i.
#[derive(Debug, Clone)]
pub struct CullenDehnen {
    params: CullenDehnenParams,
    alpha_ref: f64,
    alpha: Vec<f64>,
    /// Last α_loc of every particle, for diagnostics.
    pub alpha_loc: Vec<f64>,
}

impl CullenDehnen {
    pub fn new(params: CullenDehnenParams, alpha_ref: f64) -> Self {
        Self {
            params,
            alpha_ref,
            alpha: Vec::new(),
            alpha_loc: Vec::new(),
        }
    }
}

impl<const D: usize> ViscositySwitch<D> for CullenDehnen {
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn name(&self) -> &str {
        "CD10"
    }
    fn needs_exact_gradients(&self) -> bool {
        true
    }
    fn init(&mut self, n: usize) {
        self.alpha = vec![self.params.alpha_min; n];
        self.alpha_loc = vec![0.0; n];
    }
    fn reindex(&mut self, indices: &[usize]) {
        reindex_by(&mut self.alpha, indices);
        reindex_by(&mut self.alpha_loc, indices);
    }
    /// α_i followed by α_loc,i.
    fn state(&self) -> Vec<f64> {
        [self.alpha.as_slice(), self.alpha_loc.as_slice()].concat()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        let columns = &mut [&mut self.alpha, &mut self.alpha_loc];
        crate::restore_columns("CD10", "α, α_loc", state, columns)
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64> {
        let p = ctx.particles;
        let prm = self.params;
        let out: Vec<(f64, f64)> = active
            .par_iter()
            .zip(dt.par_iter())
            .map(|(&i, &dt)| {
                let i = i as usize;
                let hi = p.smoothing_length[i];
                let support = 2.0 * hi;
                let (alpha_loc, vsig) = local_alpha(ctx, i, &prm);
                let old = self.alpha[i];
                let new = if old < alpha_loc {
                    alpha_loc
                } else if vsig > 0.0 {
                    let tau = support / (2.0 * prm.decay_length * vsig);
                    alpha_loc + (old - alpha_loc) * (-dt / tau).exp()
                } else {
                    old
                };
                (new.max(prm.alpha_min), alpha_loc)
            })
            .collect();
        for (&i, &(a, loc)) in active.iter().zip(&out) {
            self.alpha[i as usize] = a;
            self.alpha_loc[i as usize] = loc;
        }
        let scale = crate::multiplier_scale(self.alpha_ref);
        out.into_iter().map(|(a, _)| a * scale).collect()
    }
}

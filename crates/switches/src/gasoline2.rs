//! The Gasoline2 switch (Wadsley, Keller & Quinn 2017, MNRAS 471, 2357): a
//! Cullen & Dehnen style α whose shock detector is the compression along the pressure
//! gradient, so that isotropic (adiabatic) compression and shear raise no AV.
//!
//! With V_i the linearly exact velocity gradient (∂v_a/∂x_b) and n̂_i the direction of
//! ∇P_i = Σ_j (m_j/ρ_j)(P_j − P_i) ∇_i W(r_ij, h_i), P = c²ρ:
//! - shock indicator D_i = d/(d−1) [n̂_i·V_i n̂_i + max(−∇·v_i/d, 0)] in d dimensions (3/2 and
//!   1/3 in 3D, as the paper; zero for isotropic compression, −a for a plane compression at
//!   rate a);
//! - Ḋ_i = (D_i − D_i,prev)/Δt over the particle's last step;
//! - neighbour limiter ξ_i = [½(1 − R_i)]⁴, R_i = ρ_i⁻¹ Σ_{j≠i} m_j (D_j/|S_j|) W(r_ij, h_i),
//!   |S_j| the Frobenius norm of V_j's symmetric part (as SWIFT's Gasoline scheme computes it;
//!   ½(1 − R) is clipped to [0, 1], which SWIFT does not do);
//! - A_i = 2 H_i² ξ_i max(−Ḋ_i, 0), H_i = 2h_i the kernel support;
//!   α_loc = α_max A_i/(A_i + v_sig,i²), v_sig,i = max_j [c̄_ij − min(0, v_ij·r̂_ij)];
//! - α_i jumps up to α_loc, or decays towards it at the rate ℓ c_i/h_i (integrated exactly,
//!   α ← α_loc + (α − α_loc) e^{−ℓ c Δt/h}), within [α_min, α_max].
//!
//! The multiplier is f_i = α_i/α with α the experiment's α, on the whole Π_ij as every
//! switch here (β_ij = β f̄_ij; the paper's Eq. 2).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::error::SphError;
use sph_core::particles::{divergence, reindex_by};
use sph_core::switch::{SwitchContext, ViscositySwitch};
use sph_core::{Kernel, Matrix, Vector};

/// Parameters of the Gasoline2 switch (SWIFT's Gasoline defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gasoline2Params {
    pub alpha_max: f64,
    pub alpha_min: f64,
    /// ℓ in the decay rate ℓ c/h.
    pub decay_length: f64,
    /// Kernel for ∇P and R_i (should match the run's kernel).
    pub kernel: Kernel,
}

impl Default for Gasoline2Params {
    fn default() -> Self {
        Self {
            alpha_max: 2.0,
            alpha_min: 0.0,
            decay_length: 0.2,
            kernel: Kernel::CubicSpline,
        }
    }
}

impl Gasoline2Params {
    pub fn validate(&self) -> Result<(), SphError> {
        crate::validate_alpha_bounds(self.alpha_max, self.alpha_min, self.decay_length)
    }
}

/// The shock indicator D of a velocity gradient `v` along the unit vector `n` (zero vector:
/// no direction, the first term is left out).
pub fn shock_indicator<const D: usize>(v: &Matrix<D>, n: &Vector<D>) -> f64 {
    let d = D as f64;
    let along = n.dot(&(v * n));
    d / (d - 1.0) * (along + (-divergence(v) / d).max(0.0))
}

/// The Frobenius norm of the symmetric part of `v`.
pub fn strain_norm<const D: usize>(v: &Matrix<D>) -> f64 {
    (0.5 * (v + v.transpose())).norm()
}

/// The neighbour limiter ξ = [½(1 − R)]⁴, ½(1 − R) clipped to [0, 1].
pub fn limiter(r: f64) -> f64 {
    let x = (0.5 * (1.0 - r)).clamp(0.0, 1.0);
    let x2 = x * x;
    x2 * x2
}

/// α_loc from the limiter `xi`, the rate `indicator_rate` = Ḋ, the support H and v_sig.
pub fn local_alpha(xi: f64, indicator_rate: f64, support: f64, vsig: f64, alpha_max: f64) -> f64 {
    let a = 2.0 * support * support * xi * (-indicator_rate).max(0.0);
    if a > 0.0 {
        alpha_max * a / (a + vsig * vsig)
    } else {
        0.0
    }
}

/// The switch, holding α_i, the shock indicator D_i of each particle's last evaluation and
/// D_i/|S_i| (what the neighbours' limiters read).
#[derive(Debug, Clone)]
pub struct Gasoline2 {
    params: Gasoline2Params,
    alpha_ref: f64,
    alpha: Vec<f64>,
    indicator: Vec<f64>,
    ratio: Vec<f64>,
}

impl Gasoline2 {
    pub fn new(params: Gasoline2Params, alpha_ref: f64) -> Self {
        Self {
            params,
            alpha_ref,
            alpha: Vec::new(),
            indicator: Vec::new(),
            ratio: Vec::new(),
        }
    }
}

/// D_i, D_i/|S_i| and v_sig,i of particle `i` (pure: reads the context only).
fn indicator_of<const D: usize>(
    ctx: &SwitchContext<'_, D>,
    i: usize,
    kernel: Kernel,
) -> (f64, f64, f64) {
    let p = ctx.particles;
    let (xi, hi, vi) = (p.position[i], p.smoothing_length[i], ctx.velocity[i]);
    let pressure = |k: usize| p.sound_speed[k] * p.sound_speed[k] * p.density[k];
    let p_i = pressure(i);
    let mut grad_p = Vector::<D>::zeros();
    let mut vsig: f64 = p.sound_speed[i];
    for &jj in &ctx.neighbours[i] {
        let j = jj as usize;
        let rij = ctx.domain.separation(&xi, &p.position[j]);
        let r = rij.norm();
        if r == 0.0 {
            continue;
        }
        let dw = kernel.derivative::<D>(r, hi);
        grad_p += rij * (p.mass[j] / p.density[j] * (pressure(j) - p_i) * dw / r);
        let c = (p.sound_speed[i], p.sound_speed[j]);
        vsig = vsig.max(crate::pair_signal_speed(
            c,
            &(vi - ctx.velocity[j]),
            &rij,
            r,
        ));
    }
    let norm = grad_p.norm();
    let n = if norm > 0.0 {
        grad_p / norm
    } else {
        Vector::<D>::zeros()
    };
    let v = &p.velocity_gradient_exact[i];
    let d = shock_indicator(v, &n);
    let s = strain_norm(v);
    (d, if s > 0.0 { d / s } else { 0.0 }, vsig)
}

impl<const D: usize> ViscositySwitch<D> for Gasoline2 {
    fn name(&self) -> &str {
        "G2"
    }
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn needs_exact_gradients(&self) -> bool {
        true
    }
    fn init(&mut self, n: usize) {
        self.alpha = vec![self.params.alpha_min; n];
        self.indicator = vec![0.0; n];
        self.ratio = vec![0.0; n];
    }
    fn reindex(&mut self, indices: &[usize]) {
        reindex_by(&mut self.alpha, indices);
        reindex_by(&mut self.indicator, indices);
        reindex_by(&mut self.ratio, indices);
    }
    /// α_i, D_i, D_i/|S_i|.
    fn state(&self) -> Vec<f64> {
        [self.alpha.as_slice(), &self.indicator, &self.ratio].concat()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        let columns = &mut [&mut self.alpha, &mut self.indicator, &mut self.ratio];
        crate::restore_columns("G2", "α, D, D/|S|", state, columns)
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64> {
        let p = ctx.particles;
        let prm = self.params;
        // 1. Every active particle's D_i first: the limiters read the neighbours' new values.
        let fresh: Vec<(f64, f64, f64)> = active
            .par_iter()
            .map(|&i| indicator_of(ctx, i as usize, prm.kernel))
            .collect();
        let previous: Vec<f64> = active.iter().map(|&i| self.indicator[i as usize]).collect();
        for (&i, &(d, ratio, _)) in active.iter().zip(&fresh) {
            self.indicator[i as usize] = d;
            self.ratio[i as usize] = ratio;
        }
        // 2. The limiter and α.
        let ratio = &self.ratio;
        let alpha = &self.alpha;
        let new: Vec<f64> = active
            .par_iter()
            .enumerate()
            .map(|(k, &i)| {
                let i = i as usize;
                let (d, _, vsig) = fresh[k];
                let (xi, hi) = (p.position[i], p.smoothing_length[i]);
                let mut sum = 0.0;
                for &jj in &ctx.neighbours[i] {
                    let j = jj as usize;
                    let r = ctx.domain.separation(&xi, &p.position[j]).norm();
                    sum += p.mass[j] * ratio[j] * prm.kernel.value::<D>(r, hi);
                }
                let xi_lim = limiter(sum / p.density[i]);
                let dt = dt[k];
                let rate = if dt > 0.0 {
                    (d - previous[k]) / dt
                } else {
                    0.0
                };
                let alpha_loc = local_alpha(xi_lim, rate, 2.0 * hi, vsig, prm.alpha_max);
                let old = alpha[i];
                let a = if old < alpha_loc {
                    alpha_loc
                } else {
                    let decay = prm.decay_length * p.sound_speed[i] / hi;
                    alpha_loc + (old - alpha_loc) * (-decay * dt).exp()
                };
                a.clamp(prm.alpha_min, prm.alpha_max)
            })
            .collect();
        let scale = crate::multiplier_scale(self.alpha_ref);
        active
            .iter()
            .zip(new)
            .map(|(&i, a)| {
                self.alpha[i as usize] = a;
                a * scale
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_indicator_sees_plane_compression_and_not_isotropic_compression_or_shear() {
        let n3 = Vector::<3>::new(1.0, 0.0, 0.0);
        // Plane compression at rate 2 along x: D = −2 in 3D.
        let plane = Matrix::<3>::from_diagonal(&Vector::<3>::new(-2.0, 0.0, 0.0));
        assert!((shock_indicator(&plane, &n3) + 2.0).abs() < 1e-15);
        // Isotropic compression: D = 3/2 (−a + a) = 0.
        let iso = Matrix::<3>::identity() * -2.0;
        assert_eq!(shock_indicator(&iso, &n3), 0.0);
        // 2D: the same for d = 2.
        let n2 = Vector::<2>::new(0.0, 1.0);
        let plane2 = Matrix::<2>::from_diagonal(&Vector::<2>::new(0.0, -3.0));
        assert!((shock_indicator(&plane2, &n2) + 3.0).abs() < 1e-15);
        assert_eq!(shock_indicator(&(Matrix::<2>::identity() * -3.0), &n2), 0.0);
        // Keplerian-like shear with n̂ radial (x): V = [[0, a], [b, 0]], D = 0.
        let shear = Matrix::<2>::new(0.0, 1.5, -0.5, 0.0);
        assert_eq!(shock_indicator(&shear, &Vector::<2>::new(1.0, 0.0)), 0.0);
        // Plane compression: D/|S| = −1, so R = −1 among such neighbours and ξ = 1.
        assert_eq!(shock_indicator(&plane, &n3) / strain_norm(&plane), -1.0);
        assert_eq!(limiter(-1.0), 1.0);
        assert_eq!(limiter(1.0), 0.0);
        assert_eq!(limiter(0.0), 1.0 / 16.0);
    }

    #[test]
    fn local_alpha_follows_the_detector() {
        // A = 2 H² ξ |Ḋ| = 2·0.04·1·50 = 4; v_sig = 1: α_loc = 2·4/5.
        assert!((local_alpha(1.0, -50.0, 0.2, 1.0, 2.0) - 1.6).abs() < 1e-12);
        assert_eq!(local_alpha(1.0, 50.0, 0.2, 1.0, 2.0), 0.0);
    }
}

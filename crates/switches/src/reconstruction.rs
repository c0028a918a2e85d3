//! Slope-limited reconstruction in the viscous term, without a switch (Frontiere, Raskin &
//! Owen 2017, CRKSPH; Rosswog 2020, MAGMA2): Π_ij reads the difference of the velocities
//! reconstructed linearly to the pair's midpoint, ṽ_ij = v_ij − ½ Φ_ij (V_i + V_j) r_ij, with
//! the van Leer limiter Φ_ij and MAGMA2's damping of close pairs (the engine's
//! [`sph_core::forces::Reconstruction`] has the equations). In a smooth flow ṽ_ij is of
//! second order in the particle spacing, so the dissipation vanishes there; at a shock the
//! limiter falls to zero and Π_ij is the usual one. Every multiplier is 1, so Eq. (2)'s scaling of
//! the whole Π_ij leaves both terms at full strength.
//!
//! MAGMA2's η_crit = (32π/(3N))^{1/3} in 3D is the mean particle spacing over h for N
//! neighbours within 2h; in d dimensions (V_d 2^d/N)^{1/d}, V_d the unit ball's volume.

use serde::{Deserialize, Serialize};
use sph_core::error::{SphError, check_range};
use sph_core::forces::{PairForm, Reconstruction};
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// Parameters of the reconstruction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReconstructionParams {
    /// Damp the limiter of pairs closer than the mean spacing (MAGMA2); false: Frontiere et
    /// al.'s limiter alone.
    pub damp_close_pairs: bool,
    /// N in η_crit (should match the run's neighbour number).
    pub neighbours: f64,
    /// η_fold (MAGMA2: 0.2).
    pub eta_fold: f64,
}

impl Default for ReconstructionParams {
    fn default() -> Self {
        Self {
            damp_close_pairs: true,
            neighbours: 50.0,
            eta_fold: 0.2,
        }
    }
}

impl ReconstructionParams {
    pub fn validate(&self) -> Result<(), SphError> {
        let n = self.neighbours;
        check_range("neighbours", n, (4.0..=1000.0).contains(&n), "[4, 1000]")?;
        let f = self.eta_fold;
        check_range("eta_fold", f, f > 0.0 && f <= 1.0, "(0, 1]")
    }

    /// η_crit in `dim` dimensions (0 without damping).
    pub fn eta_crit(&self, dim: usize) -> f64 {
        if !self.damp_close_pairs {
            return 0.0;
        }
        let volume = sph_core::kernel::unit_ball_volume(dim) * 2f64.powi(dim as i32);
        (volume / self.neighbours).powf(1.0 / dim as f64)
    }
}

/// How much of the AV of particle `i` survives reconstruction: over its neighbours,
/// Σ max(0, −ṽ_ij·r̂_ij) / Σ max(0, −v_ij·r̂_ij), the approach speeds that enter μ_ij with and
/// without it (0 when no neighbour approaches). 1 is the standard AV, 0 none; a linear
/// velocity field gives 0. Reads the exact gradients of the context (a snapshot measure,
/// the counterpart of a switch's multiplier for Table 1).
pub fn surviving_fraction<const D: usize>(
    ctx: &SwitchContext<'_, D>,
    i: usize,
    params: &ReconstructionParams,
) -> f64 {
    let rec = Reconstruction {
        eta_crit: params.eta_crit(D),
        eta_fold: params.eta_fold,
    };
    let p = ctx.particles;
    let (xi, vi, hi) = (p.position[i], ctx.velocity[i], p.smoothing_length[i]);
    let (mut with, mut without) = (0.0, 0.0);
    for &jj in &ctx.neighbours[i] {
        let j = jj as usize;
        let rij = ctx.domain.separation(&xi, &p.position[j]);
        let r = rij.norm();
        if r == 0.0 {
            continue;
        }
        let vr = (vi - ctx.velocity[j]).dot(&rij);
        let a_i = rij.dot(&(p.velocity_gradient_exact[i] * rij));
        let a_j = rij.dot(&(p.velocity_gradient_exact[j] * rij));
        let reconstructed = vr - rec.correction(a_i, a_j, r, hi, p.smoothing_length[j]);
        with += (-reconstructed / r).max(0.0);
        without += (-vr / r).max(0.0);
    }
    if without > 0.0 { with / without } else { 0.0 }
}

/// The method: multipliers 1, the reconstructed pair form.
#[derive(Debug, Clone)]
pub struct Reconstructed {
    form: PairForm,
}

impl Reconstructed {
    pub fn new(params: ReconstructionParams, dim: usize) -> Self {
        Self {
            form: PairForm {
                reconstruction: Some(Reconstruction {
                    eta_crit: params.eta_crit(dim),
                    eta_fold: params.eta_fold,
                }),
                ..PairForm::default()
            },
        }
    }
}

impl<const D: usize> ViscositySwitch<D> for Reconstructed {
    fn name(&self) -> &str {
        "Rec"
    }
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn needs_exact_gradients(&self) -> bool {
        true
    }
    fn pair_form(&self) -> PairForm {
        self.form
    }
    fn update(&mut self, _ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        vec![1.0; active.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_crit_is_magma2s_in_3d() {
        let p = ReconstructionParams {
            neighbours: 300.0,
            ..Default::default()
        };
        let magma2 = (32.0 * std::f64::consts::PI / (3.0 * 300.0)).powf(1.0 / 3.0);
        assert!((p.eta_crit(3) - magma2).abs() < 1e-14);
        // 2D: π (2h)² / N = (η h)².
        let p2 = ReconstructionParams::default();
        assert!((p2.eta_crit(2) - (4.0 * std::f64::consts::PI / 50.0).sqrt()).abs() < 1e-14);
        let off = ReconstructionParams {
            damp_close_pairs: false,
            ..p2
        };
        assert_eq!(off.eta_crit(2), 0.0);
    }
}

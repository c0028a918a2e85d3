//! SPHENIX (Borrow et al. 2022, MNRAS 511, 2367, Sect. 2.3; SWIFT's default scheme): a
//! simplified Cullen & Dehnen switch on the rate of compression, with the Balsara factor in
//! the pair.
//!
//! With the kernel estimate ∇·v_i (sph-core `gradients`) and H_i = 2h_i the kernel support:
//! - Ḋ_i = (∇·v_i − ∇·v_i,prev)/Δt, a finite difference over the particle's last step;
//! - S_i = H_i² max(0, −Ḋ_i) where ∇·v_i < 0, else 0;
//! - α_loc,i = α_max S_i/(c_i² + S_i);
//! - α_i jumps up to α_loc where α_loc > α_i, otherwise decays towards it on the time
//!   H_i/(ℓ c_i), integrated implicitly: α ← (α + α_loc r)/(1 + r), r = ℓ c_i Δt/H_i
//!   (as SWIFT integrates it);
//! - the pair uses α_i B_i, B_i the Balsara factor, on the whole Π_ij (β_ij = β f̄_ij, as
//!   every switch here; SWIFT keeps β constant, the `linear_only` reading).
//!
//! SWIFT multiplies the pair's means, ¼(α_i + α_j)(B_i + B_j); our engine takes the mean of
//! per-particle multipliers, ½(α_i B_i + α_j B_j), which differs by ¼(α_i − α_j)(B_i − B_j),
//! second order in the difference between neighbours. The pair term itself stays the
//! engine's Monaghan-Gingold form. The multiplier is f_i = α_i B_i/α, α the experiment's α.

use crate::balsara::{BalsaraParams, balsara_factor};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::error::SphError;
use sph_core::particles::{divergence, reindex_by};
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// Parameters of SPHENIX's viscosity (SWIFT's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SphenixParams {
    pub alpha_max: f64,
    pub alpha_min: f64,
    /// ℓ in the decay time H/(ℓ c).
    pub decay_length: f64,
}

impl Default for SphenixParams {
    fn default() -> Self {
        Self {
            alpha_max: 2.0,
            alpha_min: 0.0,
            decay_length: 0.25,
        }
    }
}

impl SphenixParams {
    pub fn validate(&self) -> Result<(), SphError> {
        crate::validate_alpha_bounds(self.alpha_max, self.alpha_min, self.decay_length)
    }
}

/// α_loc of a particle with velocity divergence `div`, rate of change `div_rate`, sound speed
/// `c` and kernel support `support`.
pub fn local_alpha(div: f64, div_rate: f64, c: f64, support: f64, alpha_max: f64) -> f64 {
    let source = if div < 0.0 {
        support * support * (-div_rate).max(0.0)
    } else {
        0.0
    };
    if source > 0.0 {
        alpha_max * source / (c * c + source)
    } else {
        0.0
    }
}

/// One step of α: a jump up to `alpha_loc`, or the implicit decay towards it.
pub fn alpha_step(
    alpha: f64,
    alpha_loc: f64,
    c: f64,
    support: f64,
    dt: f64,
    p: &SphenixParams,
) -> f64 {
    let new = if alpha_loc > alpha {
        alpha_loc
    } else {
        let r = p.decay_length * c * dt / support;
        (alpha + alpha_loc * r) / (1.0 + r)
    };
    new.max(p.alpha_min)
}

/// The switch, holding α_i and the ∇·v_i of each particle's last evaluation.
#[derive(Debug, Clone)]
pub struct Sphenix {
    params: SphenixParams,
    alpha_ref: f64,
    alpha: Vec<f64>,
    previous_divergence: Vec<f64>,
}

impl Sphenix {
    pub fn new(params: SphenixParams, alpha_ref: f64) -> Self {
        Self {
            params,
            alpha_ref,
            alpha: Vec::new(),
            previous_divergence: Vec::new(),
        }
    }
}

impl<const D: usize> ViscositySwitch<D> for Sphenix {
    fn name(&self) -> &str {
        "SPHENIX"
    }
    fn init(&mut self, n: usize) {
        self.alpha = vec![self.params.alpha_min; n];
        self.previous_divergence = vec![0.0; n];
    }
    fn reindex(&mut self, indices: &[usize]) {
        reindex_by(&mut self.alpha, indices);
        reindex_by(&mut self.previous_divergence, indices);
    }
    /// α_i followed by the previous ∇·v_i.
    fn state(&self) -> Vec<f64> {
        [self.alpha.as_slice(), self.previous_divergence.as_slice()].concat()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        let columns = &mut [&mut self.alpha, &mut self.previous_divergence];
        crate::restore_columns("SPHENIX", "α, previous ∇·v", state, columns)
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64> {
        let p = ctx.particles;
        let prm = self.params;
        let balsara = BalsaraParams::default();
        let out: Vec<(f64, f64, f64)> = active
            .par_iter()
            .zip(dt.par_iter())
            .map(|(&i, &dt)| {
                let i = i as usize;
                let gradient = &p.velocity_gradient[i];
                let div = divergence(gradient);
                let rate = if dt > 0.0 {
                    (div - self.previous_divergence[i]) / dt
                } else {
                    0.0
                };
                let (c, h) = (p.sound_speed[i], p.smoothing_length[i]);
                let support = 2.0 * h;
                let alpha_loc = local_alpha(div, rate, c, support, prm.alpha_max);
                let alpha = alpha_step(self.alpha[i], alpha_loc, c, support, dt, &prm);
                let b = balsara_factor(gradient, c, h, &balsara);
                (alpha, div, b)
            })
            .collect();
        let scale = crate::multiplier_scale(self.alpha_ref);
        active
            .iter()
            .zip(out)
            .map(|(&i, (alpha, div, b))| {
                self.alpha[i as usize] = alpha;
                self.previous_divergence[i as usize] = div;
                alpha * b * scale
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_speeding_up_raises_alpha_towards_alpha_max() {
        // ∇·v < 0 and growing in magnitude: S = H² |Ḋ|, α_loc = α_max S/(c² + S).
        // H = 0.2, Ḋ = −100, c = 1: S = 4, α_loc = 2·4/5 = 1.6.
        assert!((local_alpha(-1.0, -100.0, 1.0, 0.2, 2.0) - 1.6).abs() < 1e-12);
        // Expanding flow, or compression slowing down: no source.
        assert_eq!(local_alpha(1.0, -100.0, 1.0, 0.2, 2.0), 0.0);
        assert_eq!(local_alpha(-1.0, 100.0, 1.0, 0.2, 2.0), 0.0);
    }

    #[test]
    fn alpha_jumps_up_and_decays_implicitly() {
        let p = SphenixParams::default();
        assert_eq!(alpha_step(0.1, 1.6, 1.0, 0.2, 0.01, &p), 1.6);
        // r = ℓ c Δt/H = 0.25·1·0.8/0.2 = 1: halfway from 1 to α_loc = 0.
        assert!((alpha_step(1.0, 0.0, 1.0, 0.2, 0.8, &p) - 0.5).abs() < 1e-15);
        let floor = SphenixParams {
            alpha_min: 0.7,
            ..p
        };
        assert_eq!(alpha_step(1.0, 0.0, 1.0, 0.2, 0.8, &floor), 0.7);
    }
}

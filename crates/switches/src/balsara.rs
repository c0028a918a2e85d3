//! The Balsara (1989) switch, Cartwright & Stamatellos (2010) Eqs. (1)-(2):
//! B_i = |∇·v|_i / (|∇·v|_i + |∇×v|_i [+ 10⁻⁴ c_i/h_i]), with the kernel estimates of
//! Eqs. (4)-(5); the pair uses (B_i + B_j)/2 on the whole Π_ij, linear and quadratic term
//! alike (the paper's Eq. 2, as Balsara 1995 defines it).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::Matrix;
use sph_core::error::SphError;
use sph_core::particles::{curl_magnitude, divergence};
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// Options of the Balsara switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BalsaraParams {
    /// Add the customary 10⁻⁴ c_i/h_i to the denominator (avoids 0/0 in static gas).
    pub small_term: bool,
    /// Set B_i = 0 where ∇·v_i > 0 (the paper's Fig. 2 reading).
    pub zero_where_diverging: bool,
}

impl Default for BalsaraParams {
    fn default() -> Self {
        Self {
            small_term: true,
            zero_where_diverging: false,
        }
    }
}

impl BalsaraParams {
    pub fn validate(&self) -> Result<(), SphError> {
        Ok(())
    }
}

/// Balsara factor from a velocity-gradient tensor.
pub fn balsara_factor<const D: usize>(
    gradient: &Matrix<D>,
    sound_speed: f64,
    smoothing_length: f64,
    params: &BalsaraParams,
) -> f64 {
    let div = divergence(gradient);
    if params.zero_where_diverging && div > 0.0 {
        return 0.0;
    }
    let curl = curl_magnitude(gradient);
    let small = if params.small_term {
        1e-4 * sound_speed / smoothing_length
    } else {
        0.0
    };
    let denom = div.abs() + curl + small;
    if denom > 0.0 { div.abs() / denom } else { 0.0 }
}

/// The switch.
#[derive(Debug, Clone)]
pub struct Balsara {
    params: BalsaraParams,
}

impl Balsara {
    pub fn new(params: BalsaraParams) -> Self {
        Self { params }
    }
}

impl<const D: usize> ViscositySwitch<D> for Balsara {
    fn name(&self) -> &str {
        "B"
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        balsara_factors(ctx, active, &ctx.particles.velocity_gradient, &self.params)
    }
}

/// The Balsara factor of each active particle from `gradient` (one tensor per particle:
/// the kernel estimate for B, the linearly exact one for B-exact).
pub fn balsara_factors<const D: usize>(
    ctx: &SwitchContext<'_, D>,
    active: &[u32],
    gradient: &[Matrix<D>],
    params: &BalsaraParams,
) -> Vec<f64> {
    let p = ctx.particles;
    active
        .par_iter()
        .map(|&i| {
            let i = i as usize;
            balsara_factor(
                &gradient[i],
                p.sound_speed[i],
                p.smoothing_length[i],
                params,
            )
        })
        .collect()
}

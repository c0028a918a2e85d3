//! The disc form of AV (Lodato & Price 2010, MNRAS 405, 1212; Phantom's disc viscosity):
//! the linear term acts on approaching and receding pairs alike, so that it is a shear
//! viscosity with a known coefficient, α_SS ≈ α h/(10 H) in 3D (Murray 1996: in 2D
//! ν = α c h/8 for the Monaghan-Gingold term on every pair). The quadratic term stays on
//! approaching pairs. Every multiplier is 1 (so both terms act at full strength); the engine's μ_ij = h̄ v_ij·r_ij/(r_ij² + 0.01h̄²)
//! already holds their factor h/|r_ij|.

use serde::{Deserialize, Serialize};
use sph_core::SphError;
use sph_core::forces::PairForm;
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// The disc form has no parameters (α and β are the experiment's).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscFormParams {}

impl DiscFormParams {
    pub fn validate(&self) -> Result<(), SphError> {
        Ok(())
    }
}

/// The method: multipliers 1, AV on receding pairs too.
#[derive(Debug, Clone, Default)]
pub struct DiscForm;

impl<const D: usize> ViscositySwitch<D> for DiscForm {
    fn name(&self) -> &str {
        "LP10"
    }
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn pair_form(&self) -> PairForm {
        PairForm {
            receding_pairs: true,
            ..PairForm::default()
        }
    }
    fn update(&mut self, _ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        vec![1.0; active.len()]
    }
}

//! The Balsara factor of [`crate::balsara`] on the linearly exact velocity gradient of
//! Cullen & Dehnen (2010, Eq. 18) instead of the paper's kernel estimate (Eqs. 4-5):
//! B_i = |∇·v|_i / (|∇·v|_i + |∇×v|_i [+ 10⁻⁴ c_i/h_i]) with ∇v_i = D_i T_i⁻¹. The kernel
//! estimate carries an error of the order of |∇v| from particle disorder, which in a
//! Keplerian disc (∇·v = 0) is most of B's ∇·v; the exact estimate has none on a linear
//! velocity field and O(h²/R²) on a Keplerian one, so the difference between this switch
//! and B measures how much of B's residual viscosity is gradient noise. The worked example
//! of `docs/adding-a-switch.md`.

use crate::balsara::{BalsaraParams, balsara_factors};
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// The switch: B_i of the exact gradient, with B's options.
#[derive(Debug, Clone)]
pub struct BalsaraExact {
    params: BalsaraParams,
}

impl BalsaraExact {
    pub fn new(params: BalsaraParams) -> Self {
        Self { params }
    }
}

impl<const D: usize> ViscositySwitch<D> for BalsaraExact {
    fn name(&self) -> &str {
        "B-exact"
    }
    // It reads the exact gradient only, so the engine skips the kernel estimate's sum
    // and computes the exact one.
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn needs_exact_gradients(&self) -> bool {
        true
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        // B's factor, on the exact gradient instead of the kernel estimate.
        balsara_factors(
            ctx,
            active,
            &ctx.particles.velocity_gradient_exact,
            &self.params,
        )
    }
}

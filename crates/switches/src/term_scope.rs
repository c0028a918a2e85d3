//! Which terms of Π_ij a switch's multipliers scale. Eq. (2) of Cartwright & Stamatellos
//! (2010), the engine's default, scales the whole pair term, Π_ij → f̄_ij Π_ij, its quadratic
//! part β μ_ij² with the linear α c̄ μ_ij. A wrapper sets the scope for any base switch: the
//! linear term only ([`crate::linear_only`], Phantom's form) or the whole term
//! ([`crate::chen_nixon`], which undoes a linear-only base). The base's multipliers, state
//! and gradients are untouched; only [`ViscositySwitch::pair_form`] changes.

use sph_core::forces::PairForm;
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// A base switch whose multiplier scales the linear term only (`linear_term_only`) or the
/// whole Π_ij.
pub struct TermScope<const D: usize> {
    base: Box<dyn ViscositySwitch<D>>,
    linear_term_only: bool,
    name: String,
}

impl<const D: usize> TermScope<D> {
    /// `base` with its multiplier on the linear term only, or on the whole Π_ij; `suffix`
    /// follows the base's name in tables.
    pub fn new(base: Box<dyn ViscositySwitch<D>>, linear_term_only: bool, suffix: &str) -> Self {
        let name = format!("{} {suffix}", base.name());
        Self {
            base,
            linear_term_only,
            name,
        }
    }
}

impl<const D: usize> ViscositySwitch<D> for TermScope<D> {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, n: usize) {
        self.base.init(n)
    }
    fn reindex(&mut self, indices: &[usize]) {
        self.base.reindex(indices)
    }
    fn state(&self) -> Vec<f64> {
        self.base.state()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        self.base.restore(state)
    }
    fn needs_kernel_gradients(&self) -> bool {
        self.base.needs_kernel_gradients()
    }
    fn needs_exact_gradients(&self) -> bool {
        self.base.needs_exact_gradients()
    }
    fn pair_form(&self) -> PairForm {
        PairForm {
            linear_term_only: self.linear_term_only,
            ..self.base.pair_form()
        }
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64> {
        self.base.update(ctx, active, dt)
    }
}

//! The interface between the engine and an artificial-viscosity switch.
//!
//! Once per step the engine has, for every active particle, its neighbours, its density and
//! two estimates of the velocity gradient. A switch turns these into a per-particle AV
//! multiplier f_i; the pair force uses α (f_i + f_j)/2 (Cartwright & Stamatellos 2010,
//! Eq. 2). Implementations live in the `switches` crate, one file each.

use crate::particles::Particles;

/// What a switch may read: the particle state (with *predicted* velocities for all
/// particles) and the symmetric neighbour lists of the active particles.
pub struct SwitchContext<'a, const D: usize> {
    pub particles: &'a Particles<D>,
    /// Velocities predicted to the current time, for every particle.
    pub velocity: &'a [crate::Vector<D>],
    /// `neighbours[i]`: all j with |r_ij| < 2 max(h_i, h_j), valid for active i.
    pub neighbours: &'a [Vec<u32>],
    /// Simulation time (code units).
    pub time: f64,
    /// Open or periodic: separations are `domain.separation(x_i, x_j)`.
    pub domain: crate::boundary::Domain<D>,
}

/// An artificial-viscosity switch.
pub trait ViscositySwitch<const D: usize>: Send + Sync {
    /// Short name used in tables (e.g. "B", "TDV").
    fn name(&self) -> &str;

    /// Called once with the particle count before the first step, so a switch with
    /// per-particle state can size it.
    fn init(&mut self, _particle_count: usize) {}

    /// Called when the engine renumbers the particles: when a point mass accretes some
    /// (the survivors keep their order) and at every block, when it puts them in spatial
    /// order. The new particle k is the old particle `indices[k]`; a switch with
    /// per-particle state renumbers it the same way (see
    /// [`crate::particles::reindex_by`]), so that it stays indexed like the particles.
    fn reindex(&mut self, _indices: &[usize]) {}

    /// The switch's own per-particle state (e.g. α_i), flattened, for checkpoints.
    fn state(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Restores what [`ViscositySwitch::state`] returned; `Err` if it does not fit.
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        if state.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "switch `{}` has no state, the checkpoint holds {} values",
                self.name(),
                state.len()
            ))
        }
    }

    /// Whether the switch reads the kernel estimate of the velocity gradient
    /// (`velocity_gradient`, the paper's Eqs. 4-5). For a switch that does not, the engine
    /// skips that sum (unless `av_only_where_converging` needs it, and in
    /// [`crate::Simulation::refresh`]) and `velocity_gradient` holds zeros.
    fn needs_kernel_gradients(&self) -> bool {
        true
    }

    /// Whether the switch reads the linearly exact gradients (`velocity_gradient_exact`,
    /// `acceleration_gradient_exact`). They cost as much again as the kernel estimate, so
    /// the engine computes them only for a switch that asks (and in
    /// [`crate::Simulation::refresh`]); otherwise they hold zeros.
    fn needs_exact_gradients(&self) -> bool {
        false
    }

    /// The form of the AV pair term this switch works with ([`crate::forces::PairForm`]):
    /// by default the multiplier scales the whole Π_ij (Eq. 2 of Cartwright & Stamatellos
    /// 2010); a switch may ask for the disc form, the multiplier on the linear term only, or
    /// reconstructed velocities. A form that reconstructs must also ask for the exact
    /// gradients.
    fn pair_form(&self) -> crate::forces::PairForm {
        crate::forces::PairForm::default()
    }

    /// Returns the multiplier f_i for each active particle `active[k]`, whose current time
    /// step is `dt[k]` (for switches that integrate a state in time).
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64>;
}

/// The trivial switch: f_i = 1, AV everywhere.
#[derive(Debug, Clone, Default)]
pub struct NoSwitch;

impl<const D: usize> ViscositySwitch<D> for NoSwitch {
    fn name(&self) -> &str {
        "none"
    }
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn update(&mut self, _ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        vec![1.0; active.len()]
    }
}

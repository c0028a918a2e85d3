//! `sph-core`: a smoothed particle hydrodynamics engine, generic over the spatial dimension `D`.
//!
//! Code units throughout: G = 1, lengths in au, masses in solar masses, so the time unit is
//! yr/2π and the velocity unit is about 29.78 km/s. Conversions live in [`units`] only.
//!
//! Data flow of one step (see `ARCHITECTURE.md`): [`neighbours`] builds a tree over the
//! predicted positions, [`density`] solves for h and ρ of the active particles, [`gradients`]
//! estimates ∇v, the [`switch::ViscositySwitch`] sets the AV multipliers, [`forces`] computes
//! accelerations, and [`integrator`] kicks and drifts with block time steps.
//!
//! The engine knows nothing of any particular paper: experiments live in the `repro` crate.

pub mod boundary;
pub mod checkpoint;
pub mod density;
pub mod dissipation;
pub mod eos;
pub mod error;
pub mod forces;
pub mod gradients;
pub mod gravity;
pub mod integrator;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod switch;
pub mod units;

pub use error::SphError;
pub use integrator::{
    CourantSignal, PhaseSeconds, PointMassForces, Simulation, SimulationConfig, StepCriteria,
    StepStats, TimeStepping,
};
pub use kernel::Kernel;
pub use particles::Particles;

/// A position, velocity or acceleration in `D` dimensions.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;
/// A `D`×`D` matrix, used for velocity-gradient tensors.
pub type Matrix<const D: usize> = nalgebra::SMatrix<f64, D, D>;

/// What the unit tests of several modules share.
#[cfg(test)]
pub(crate) mod test_support {
    /// Reproducible numbers in [0, 1) from a 64-bit linear congruential generator (Knuth's
    /// MMIX constants), the top 53 bits of its state.
    pub fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }
}

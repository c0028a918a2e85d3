//! Which term of the artificial viscosity does the work: every particle's AV heating rate
//! split by the term of Π_ij it comes from ([`forces::viscous_heating_terms`]), at a
//! synchronised state. A diagnostic: it reads the state and changes nothing.

use crate::Simulation;
use crate::forces::{self, Viscosity, ViscousHeating};
use crate::particles::NeighbourView;
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// du_i/dt of every particle from the linear and the quadratic AV term (and the quadratic
    /// term with β unswitched), in particle order, with the current velocities and the
    /// densities, multipliers and neighbour lists of each particle's last step. Call it at a
    /// synchronisation point, where every list is valid.
    pub fn viscous_heating(&self) -> Vec<ViscousHeating> {
        let cfg = &self.config;
        let visc = Viscosity {
            alpha: cfg.alpha,
            beta: cfg.beta,
            form: self.pair_form(),
        };
        let view = NeighbourView {
            particles: &self.particles,
            velocity: &self.particles.velocity,
            factors: &self.pair_factors,
        };
        (0..self.particles.len())
            .into_par_iter()
            .map(|i| {
                forces::viscous_heating_terms(
                    cfg.kernel,
                    &visc,
                    &self.domain,
                    &view,
                    i,
                    &self.neighbours[i],
                )
            })
            .collect()
    }
}

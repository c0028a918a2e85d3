//! Accretion of gas particles onto point masses.

use super::Simulation;
use crate::Vector;
use crate::gravity::PointMass;

/// Gas accreted by one point mass so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accretion<const D: usize> {
    /// Number of particles accreted.
    pub particles: usize,
    /// Their total mass (M_sun).
    pub mass: f64,
    /// Their total momentum at accretion (code units), handed to the point mass.
    pub momentum: Vector<D>,
}

impl<const D: usize> Default for Accretion<D> {
    fn default() -> Self {
        Self {
            particles: 0,
            mass: 0.0,
            momentum: Vector::zeros(),
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// Accretion, at the end of every particle's own step: of the particles in `active`
    /// (which have just been kicked to the end of their step), those within the accretion
    /// radius of a point mass are removed (the first such mass in `point_masses` takes it)
    /// and their mass and momentum booked on that mass. Returns the remaining active
    /// particles, renumbered, with their desired steps.
    ///
    /// A particle is removed at the end of the step that took it inside, a step chosen while
    /// it was outside; it never takes a step inside a sink, where the unsoftened potential
    /// would demand ever smaller ones. The point masses' motions are prescribed, so the booked
    /// mass does not change their gravity; it is reported by [`Self::accreted`]. An integrated
    /// body also takes it: its mass grows and its velocity (both the half-step one it drifts
    /// with and the last full one) becomes the mass-weighted mean, so that momentum is
    /// conserved. If every
    /// particle would go, none is removed (there would be no gas left to simulate).
    pub(super) fn accrete_among(&mut self, active: Vec<u32>, dt: Vec<f64>) -> (Vec<u32>, Vec<f64>) {
        match self.accrete(&active, &active, &|sim, i| sim.particles.velocity[i]) {
            None => (active, dt),
            Some(new_index) => active
                .iter()
                .zip(dt)
                .filter(|&(&i, _)| new_index[i as usize] != u32::MAX)
                .map(|(&i, d)| (new_index[i as usize], d))
                .unzip(),
        }
    }

    /// Accretion of the `candidates` (distinct indices) as [`Self::accrete_among`] describes,
    /// each booked with the velocity `velocity_now(self, i)` it has now. The neighbour lists
    /// of `lists_of` are renumbered (see [`Self::remove_particles`]). Returns each old
    /// particle's new index (`u32::MAX` if accreted), or `None` if none was.
    pub(super) fn accrete(
        &mut self,
        candidates: &[u32],
        lists_of: &[u32],
        velocity_now: &dyn Fn(&Self, usize) -> Vector<D>,
    ) -> Option<Vec<u32>> {
        if self.point_masses.iter().all(|m| m.accretion_radius <= 0.0) {
            return None;
        }
        let centres = self.point_mass_positions();
        let n = self.particles.len();
        let taker = |i: usize| {
            let x = self.particles.position[i];
            self.point_masses
                .iter()
                .zip(&centres)
                .position(|(m, c)| (x - c).norm() < m.accretion_radius)
        };
        let taken: Vec<(usize, usize)> = candidates
            .iter()
            .filter_map(|&i| taker(i as usize).map(|k| (i as usize, k)))
            .collect();
        if taken.is_empty() || taken.len() == n {
            return None;
        }
        let velocities: Vec<Vector<D>> =
            taken.iter().map(|&(i, _)| velocity_now(self, i)).collect();
        for (&(i, k), &v) in taken.iter().zip(&velocities) {
            let m = self.particles.mass[i];
            let a = &mut self.accreted[k];
            a.particles += 1;
            a.mass += m;
            a.momentum += v * m;
            if let Some(b) = self.bodies[k].as_mut() {
                let body_mass = self.point_masses[k].mass;
                let total = body_mass + m;
                b.velocity = (b.velocity * body_mass + v * m) / total;
                b.velocity_half = (b.velocity_half * body_mass + v * m) / total;
                // The acceleration its opening kick will use: without the taken particle's
                // pull (that particle gets no opening kick to match it), and the same force
                // on the larger mass (the gas was pulled by the old one).
                if b.feels_gas {
                    let gas = PointMass {
                        mass: m,
                        ..self.point_masses[k]
                    };
                    b.acceleration -= gas.acceleration(&b.position, &self.particles.position[i]);
                }
                b.acceleration *= body_mass / total;
                self.point_masses[k].mass = total;
            }
        }
        let removed: Vec<usize> = taken.iter().map(|&(i, _)| i).collect();
        Some(self.remove_particles(&removed, lists_of))
    }
}

//! The point masses integrated as bodies: their accelerations (from each other and the gas),
//! levels and kicks.

use super::Simulation;
use crate::Vector;
use crate::error::SphError;
use crate::gravity::PointMass;
use rayon::prelude::*;
use std::f64::consts::PI;

impl<const D: usize> Simulation<D> {
    /// Indices (in `point_masses`) of the integrated bodies.
    pub(super) fn integrated_bodies(&self) -> Vec<usize> {
        (0..self.bodies.len())
            .filter(|&k| self.bodies[k].is_some())
            .collect()
    }

    /// The bodies `which` whose steps end now.
    fn bodies_ending_now(&self) -> Vec<usize> {
        self.integrated_bodies()
            .into_iter()
            .filter(|&k| {
                let b = self.bodies[k].as_ref().expect("integrated");
                b.step_start + self.step_ticks(b.level) == self.tick
            })
            .collect()
    }

    /// Sets the acceleration of each body in `which` at the current time and returns its
    /// desired step. The pull of the other point masses, a = Σ_k −G M_k d/(|d|² + ε²)^{3/2}
    /// with ε the larger softening of the pair, and if the body feels the gas, of every gas
    /// particle, G m_j (x_j − X)/(|x_j − X|² + ε_b²)^{3/2}: the reaction to the body's pull on
    /// it (summed in fixed chunks in a fixed order, so the same on any thread count). Step:
    /// `orbit_fraction` of 2π/Ω, Ω² = Σ_k G (M_b + M_k)/(|d|² + ε²)^{3/2} (the relative
    /// orbit's frequency), at most dt_max.
    pub(super) fn body_accelerations(&mut self, which: &[usize]) -> Vec<f64> {
        let positions = self.point_mass_positions();
        let cfg = &self.config;
        let mut out = Vec::with_capacity(which.len());
        for &k in which {
            let me = self.point_masses[k];
            let x = positions[k];
            let mut a = Vector::<D>::zeros();
            let mut omega2 = 0.0;
            for (l, other) in self.point_masses.iter().enumerate() {
                if l == k {
                    continue;
                }
                let pair = PointMass {
                    softening: me.softening.max(other.softening),
                    ..*other
                };
                a += pair.acceleration(&x, &positions[l]);
                // The pair's relative orbit: G (M_b + M_k)/(|d|² + ε²)^{3/2}.
                let both = PointMass {
                    mass: me.mass + other.mass,
                    ..pair
                };
                omega2 += both.omega_squared(&x, &positions[l]);
            }
            let body = self.bodies[k].as_mut().expect("integrated");
            if body.feels_gas {
                const CHUNK: usize = 4096;
                let p = &self.particles;
                let partial: Vec<Vector<D>> = p
                    .position
                    .par_chunks(CHUNK)
                    .zip(p.mass.par_chunks(CHUNK))
                    .map(|(xs, ms)| {
                        xs.iter()
                            .zip(ms)
                            .fold(Vector::<D>::zeros(), |sum, (xj, &mj)| {
                                let gas = PointMass {
                                    mass: mj,
                                    softening: me.softening,
                                    ..me
                                };
                                sum + gas.acceleration(&x, xj)
                            })
                    })
                    .collect();
                a += partial.iter().fold(Vector::<D>::zeros(), |s, v| s + v);
            }
            body.acceleration = a;
            let mut dt = cfg.dt_max;
            if omega2 > 0.0 {
                dt = dt.min(cfg.orbit_fraction * 2.0 * PI / omega2.sqrt());
            }
            out.push(dt);
        }
        out
    }

    /// Chooses new levels for the bodies `which` (powers of two, larger steps only where
    /// aligned, as for the gas).
    pub(super) fn assign_body_levels(
        &mut self,
        which: &[usize],
        dt: &[f64],
        initial: bool,
    ) -> Result<(), SphError> {
        for (&k, &want) in which.iter().zip(dt) {
            self.deepen_for(want)
                .map_err(|dt_min| SphError::BodyTimeStepTooSmall {
                    body: k,
                    dt: want,
                    dt_min,
                })?;
            let current = self.bodies[k].as_ref().expect("integrated").level;
            let l = self.level_for(want, current, initial);
            let tick = self.tick;
            let b = self.bodies[k].as_mut().expect("integrated");
            b.level = l;
            b.step_start = tick;
        }
        Ok(())
    }

    /// The bodies whose steps end now: their accelerations (from the gas where it is now,
    /// before accretion) and closing kicks. Returns them with their desired steps.
    pub(super) fn close_body_steps(&mut self) -> (Vec<usize>, Vec<f64>) {
        let bodies = self.bodies_ending_now();
        let body_dt = self.body_accelerations(&bodies);
        let tl = self.tick_length();
        for &k in &bodies {
            let ticks = self.step_ticks(self.bodies[k].as_ref().expect("integrated").level);
            let b = self.bodies[k].as_mut().expect("integrated");
            b.velocity = b.velocity_half + b.acceleration * (0.5 * ticks as f64 * tl);
        }
        (bodies, body_dt)
    }

    pub(super) fn open_body_kick(&mut self, k: usize) {
        let tl = self.tick_length();
        let ticks = self.step_ticks(self.bodies[k].as_ref().expect("integrated").level);
        let b = self.bodies[k].as_mut().expect("integrated");
        b.velocity_half = b.velocity + b.acceleration * (0.5 * ticks as f64 * tl);
    }
}

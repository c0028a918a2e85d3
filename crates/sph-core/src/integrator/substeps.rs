//! The step with the point masses' pull substepped inside each SPH step
//! ([`PointMassForces::Substepped`]): impulse multiple time stepping (RESPA; Tuckerman,
//! Berne & Martyna 1992), as Phantom's `substepping.F90` (Price et al. 2018, Sect. 2.3.3).
//!
//! A particle's SPH step of Δ = 2^(L−l) ticks holds 2^(m−l) substeps of δ = 2^(L−m) ticks
//! (m ≥ l, its substep level, chosen with its SPH level):
//! 1. at t₀: v ← v + a_SPH(t₀) Δ/2, then v ← v + a_pm(t₀) δ/2;
//! 2. each substep: r ← r + v δ (with every other particle, on the common tick grid), then
//!    at its end a_pm is evaluated where the particle is and v ← v + a_pm δ/2, and at the
//!    start of the next v ← v + a_pm δ/2;
//! 3. at t₀ + Δ the SPH forces are recomputed (as in the step of `mod.rs`, with the
//!    neighbours' velocities predicted along both accelerations), and the closing kicks are
//!    v ← v + a_pm δ/2 + a_SPH Δ/2.
//!
//! With δ = Δ this is the kick-drift-kick of `InStep` with the two accelerations kicked in
//! turn; for a force-free gas it is the leapfrog of the point masses' pull with step δ. At
//! each substep's end the substep is chosen again, as the gas's levels are (shorter at any
//! end, longer only where aligned to it, never longer than what is left of the SPH step's
//! grid), so that a particle falling towards a point mass within one SPH step shortens its
//! substeps as it goes. The SPH step is set by C_cour h/v_sig and
//! C_acc sqrt(h/|a_SPH|); the substep by f_orb 2π/Ω (Ω² = Σ G M/(d² + ε²)^{3/2}), so the
//! orbit criterion no longer shortens the SPH step. A substep costs the pull of the point
//! masses and two kicks, no neighbour. Accretion is checked at the end of every substep.
//! A particle update is an SPH step's end, as without substeps (and as Phantom counts);
//! the substeps are counted in [`crate::StepStats::point_mass_substeps`].

use super::sph_step::DesiredSteps;
use super::{PointMassForces, Simulation, SimulationConfig};
use crate::Vector;
use crate::error::SphError;
use rayon::prelude::*;

/// The substep of the point masses' pull a particle asks for: f_orb 2π/Ω with
/// Ω² = Σ G M/(d² + ε²)^{3/2} (`omega_squared`), at most dt_max (which it is where nothing
/// pulls).
pub(super) fn desired_substep(cfg: &SimulationConfig, omega_squared: f64) -> f64 {
    if omega_squared > 0.0 {
        cfg.dt_max
            .min(cfg.orbit_fraction * 2.0 * std::f64::consts::PI / omega_squared.sqrt())
    } else {
        cfg.dt_max
    }
}

impl<const D: usize> Simulation<D> {
    /// Ticks of particle i's substep.
    fn substep_ticks(&self, i: usize) -> u64 {
        self.step_ticks(self.substep_level[i])
    }

    /// The start of a substepped run: every particle's SPH state, pull, levels and opening
    /// kicks (the counterpart of the end of [`Simulation::new`] for `InStep`).
    pub(super) fn start_substepped(&mut self) -> Result<(), SphError> {
        let n = self.particles.len();
        let all: Vec<u32> = (0..n as u32).collect();
        let steps = self.compute(&all, &vec![0.0; n], false)?;
        let bodies = self.integrated_bodies();
        let body_dt = self.body_accelerations(&bodies);
        let (all, steps) = self.accrete_active(all, steps, (Vec::new(), Vec::new())).0;
        self.assign_body_levels(&bodies, &body_dt, true)?;
        self.assign_levels(&all, &steps.step, true)?;
        self.assign_substep_levels(&all, &steps.substep, true)?;
        for &i in &all {
            self.open_substepped_step(i as usize);
        }
        for &k in &bodies {
            self.open_body_kick(k);
        }
        Ok(())
    }

    /// [`Simulation::advance_block_observed`] with substepped point-mass forces.
    pub(super) fn advance_block_substepped(
        &mut self,
        observe: &mut dyn FnMut(&Self, &[u32]),
    ) -> Result<(), SphError> {
        debug_assert_eq!(self.config.point_mass_forces, PointMassForces::Substepped);
        // The block's end, counted in blocks: the grid may deepen within it.
        let block = self.tick / self.step_ticks(0) + 1;
        self.check_clock(block)?;
        while self.tick < block * self.step_ticks(0) {
            let end = block * self.step_ticks(0);
            let clock = std::time::Instant::now();
            // The next event: the end of the shortest substep (substeps are powers of two
            // aligned to their own length, so the shortest ends first) or of a body's step.
            let deepest = self.substep_level.iter().copied().max().unwrap_or(0);
            let shortest = self.step_ticks(deepest);
            let next_end = self
                .bodies
                .iter()
                .flatten()
                .map(|b| b.step_start + self.step_ticks(b.level))
                .fold((self.tick / shortest + 1) * shortest, u64::min)
                .min(end);
            self.drift((next_end - self.tick) as f64 * self.tick_length());
            self.tick = next_end;
            let tick = self.tick;
            let tl = self.tick_length();
            // The particles whose substep ends now, and among them those whose SPH step
            // does (`active`): the rest are `between` SPH steps.
            let (active, between) = self.substeps_ending_at(tick);
            self.stats.point_mass_substeps += (active.len() + between.len()) as u64;
            if !active.is_empty() {
                // (Only the SPH sums read the predicted velocities.)
                self.predict_substepped();
            }
            self.stats.phase_seconds.drift_and_predict += clock.elapsed().as_secs_f64();
            let dts: Vec<f64> = active
                .iter()
                .map(|&i| self.step_ticks(self.level[i as usize]) as f64 * tl)
                .collect();
            // The SPH forces of `active`, and their pull where they are now (a tick where
            // only substeps end computes none).
            let steps = if active.is_empty() {
                DesiredSteps {
                    step: Vec::new(),
                    substep: Vec::new(),
                }
            } else {
                self.compute(&active, &dts, false)?
            };
            let clock = std::time::Instant::now();
            let between_substep = self.update_pull(&between);
            // Closing kicks: the substep's half kick of the new pull, and for `active` the
            // SPH step's half kick of the new SPH acceleration.
            for (k, &i) in active.iter().enumerate() {
                let i = i as usize;
                let half_sub = 0.5 * self.substep_ticks(i) as f64 * tl;
                self.particles.velocity[i] = self.velocity_half[i]
                    + self.external_acceleration[i] * half_sub
                    + self.hydro_acceleration[i] * (0.5 * dts[k]);
            }
            for &i in &between {
                let i = i as usize;
                let half_sub = 0.5 * self.substep_ticks(i) as f64 * tl;
                self.velocity_half[i] += self.external_acceleration[i] * half_sub;
            }
            // The bodies whose steps end now, as in the step without substeps.
            let (bodies, body_dt) = self.close_body_steps();
            let ((active, steps), (between, between_substep)) =
                self.accrete_active(active, steps, (between, between_substep));
            self.assign_body_levels(&bodies, &body_dt, false)?;
            self.assign_levels(&active, &steps.step, false)?;
            self.assign_substep_levels(&active, &steps.substep, true)?;
            self.assign_substep_levels(&between, &between_substep, false)?;
            for &i in &active {
                self.step_start[i as usize] = self.tick;
                self.open_substepped_step(i as usize);
            }
            // (The grid may have deepened in the assignments: the tick length is read again.)
            let tl = self.tick_length();
            for &i in &between {
                let i = i as usize;
                let half_sub = 0.5 * self.substep_ticks(i) as f64 * tl;
                self.velocity_half[i] += self.external_acceleration[i] * half_sub;
            }
            for &k in &bodies {
                self.open_body_kick(k);
            }
            self.stats.phase_seconds.drift_and_predict += clock.elapsed().as_secs_f64();
            observe(self, &active);
        }
        Ok(())
    }

    /// The particles whose substep ends at `tick`, and among them (`active`) those whose SPH
    /// step does; the rest are between SPH steps. Both in increasing index, found in runs
    /// of particles on the threads and joined in order. (Step lengths are powers of two of
    /// ticks, so "a multiple of the substep" is a mask, not a division: the scan was the
    /// one serial pass over every particle in a substep.)
    fn substeps_ending_at(&self, tick: u64) -> (Vec<u32>, Vec<u32>) {
        const PARTICLES_PER_TASK: usize = 8192;
        let (levels, start, sub) = (&self.level, &self.step_start, &self.substep_level);
        let runs: Vec<(Vec<u32>, Vec<u32>)> = (0..self.particles.len())
            .into_par_iter()
            .step_by(PARTICLES_PER_TASK)
            .map(|first| {
                let (mut active, mut between) = (Vec::new(), Vec::new());
                let last = (first + PARTICLES_PER_TASK).min(levels.len());
                for i in first..last {
                    let into = tick - start[i];
                    if into & (self.step_ticks(sub[i]) - 1) == 0 {
                        if into == self.step_ticks(levels[i]) {
                            active.push(i as u32);
                        } else {
                            between.push(i as u32);
                        }
                    }
                }
                (active, between)
            })
            .collect();
        let (mut active, mut between) = (Vec::new(), Vec::new());
        for (a, b) in runs {
            active.extend_from_slice(&a);
            between.extend_from_slice(&b);
        }
        (active, between)
    }

    /// Every particle's velocity now, for the neighbour sums: the velocity it drifts with,
    /// less the parts of its two opening kicks not yet due,
    /// v = v_drift + a_SPH (t − t_mid) + a_pm (t − t_mid,sub), where t_mid is the middle of
    /// its SPH step and t_mid,sub of the substep that holds t (or ends at t).
    fn predict_substepped(&mut self) {
        let tick = self.tick;
        let tl = self.tick_length();
        let mut pred = std::mem::take(&mut self.predicted);
        pred.resize(self.particles.len(), Vector::zeros());
        pred.par_iter_mut().enumerate().for_each(|(j, v)| {
            let step = self.step_ticks(self.level[j]) as f64;
            let t_mid = self.step_start[j] as f64 + 0.5 * step;
            let sub = self.substep_ticks(j);
            // (The substep is a power of two of ticks: the remainder is a mask.)
            let into = match (tick - self.step_start[j]) & (sub - 1) {
                0 => sub,
                into => into,
            };
            *v = self.velocity_half[j]
                + self.hydro_acceleration[j] * ((tick as f64 - t_mid) * tl)
                + self.external_acceleration[j] * ((into as f64 - 0.5 * sub as f64) * tl);
        });
        self.predicted = pred;
    }

    /// The point masses' pull on each of `which` where it is now (the SPH step's end sets
    /// it for the active particles, in the force phase); returns each one's desired
    /// substep, f_orb 2π/Ω (dt_max where nothing pulls), as the force phase computes it.
    fn update_pull(&mut self, which: &[u32]) -> Vec<f64> {
        let centres = self.point_mass_positions();
        let masses = &self.point_masses;
        let position = &self.particles.position;
        let cfg = &self.config;
        let pulls: Vec<(Vector<D>, f64)> = which
            .par_iter()
            .map(|&i| {
                let x = position[i as usize];
                let mut a = Vector::<D>::zeros();
                let mut omega2 = 0.0;
                for (m, at) in masses.iter().zip(&centres) {
                    a += m.acceleration(&x, at);
                    omega2 += m.omega_squared(&x, at);
                }
                (a, desired_substep(cfg, omega2))
            })
            .collect();
        let mut substep = Vec::with_capacity(which.len());
        for (&i, (a, dt)) in which.iter().zip(pulls) {
            self.external_acceleration[i as usize] = a;
            substep.push(dt);
        }
        substep
    }

    /// Accretion at the end of a substep, of the `active` particles (at the end of their
    /// SPH steps, with their full velocity) and of those `between` SPH steps (with their
    /// velocity now: the one they drifted with, plus the pull's closing half kick just
    /// given, less the part of the SPH opening kick not yet due). Returns the
    /// survivors, renumbered, with their desired steps.
    #[allow(clippy::type_complexity)]
    fn accrete_active(
        &mut self,
        active: Vec<u32>,
        steps: DesiredSteps,
        between: (Vec<u32>, Vec<f64>),
    ) -> ((Vec<u32>, DesiredSteps), (Vec<u32>, Vec<f64>)) {
        let candidates: Vec<u32> = active.iter().chain(&between.0).copied().collect();
        let tl = self.tick_length();
        let velocity_now = |sim: &Self, i: usize| {
            let step = sim.step_ticks(sim.level[i]);
            if sim.step_start[i] + step == sim.tick {
                sim.particles.velocity[i]
            } else {
                let t_mid = sim.step_start[i] as f64 + 0.5 * step as f64;
                sim.velocity_half[i] + sim.hydro_acceleration[i] * ((sim.tick as f64 - t_mid) * tl)
            }
        };
        let Some(new_index) = self.accrete(&candidates, &active, &velocity_now) else {
            return ((active, steps), between);
        };
        let kept = |i: &u32| new_index[*i as usize] != u32::MAX;
        let mut survivors = Vec::with_capacity(active.len());
        let mut step = Vec::with_capacity(active.len());
        let mut substep = Vec::with_capacity(active.len());
        for (k, i) in active.iter().enumerate() {
            if kept(i) {
                survivors.push(new_index[*i as usize]);
                step.push(steps.step[k]);
                substep.push(steps.substep[k]);
            }
        }
        let between = between
            .0
            .iter()
            .zip(between.1)
            .filter(|(i, _)| kept(i))
            .map(|(&i, dt)| (new_index[i as usize], dt))
            .unzip();
        ((survivors, DesiredSteps { step, substep }), between)
    }

    /// Substep levels for `which` from their desired substeps: the smallest level whose step
    /// is not above it, never a longer substep than the SPH step, and (unless their SPH
    /// step starts now, `step_start`) a longer one only where the clock is aligned to it.
    fn assign_substep_levels(
        &mut self,
        which: &[u32],
        want: &[f64],
        step_start: bool,
    ) -> Result<(), SphError> {
        for (&i, &dt) in which.iter().zip(want) {
            let i = i as usize;
            self.deepen_for(dt)
                .map_err(|dt_min| SphError::TimeStepTooSmall {
                    particle: i,
                    dt,
                    dt_min,
                    state: format!(
                        "the point masses' substep, id {}, |r| = {:.4e} (code units)",
                        self.particles.id[i],
                        self.particles.position[i].norm()
                    ),
                })?;
            let l = self.level_for(dt, self.substep_level[i], step_start);
            // (After `assign_levels`, so in global stepping too the substep is not longer
            // than the SPH step every particle then shares.)
            self.substep_level[i] = l.max(self.level[i]);
        }
        Ok(())
    }

    /// The opening kicks of particle i's SPH step and of its first substep.
    fn open_substepped_step(&mut self, i: usize) {
        let tl = self.tick_length();
        let step = self.step_ticks(self.level[i]) as f64 * tl;
        let sub = self.substep_ticks(i) as f64 * tl;
        self.velocity_half[i] = self.particles.velocity[i]
            + self.hydro_acceleration[i] * (0.5 * step)
            + self.external_acceleration[i] * (0.5 * sub);
    }
}

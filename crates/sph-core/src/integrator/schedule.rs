//! The block schedule: integer ticks, power-of-two levels, the desired step of a particle
//! and the level it gets.

use super::{Simulation, SimulationConfig, TimeStepping, stats::Criterion};
use crate::Vector;
use crate::error::SphError;
use std::f64::consts::PI;

/// A particle's desired step and the criterion that set it: the smallest of
/// C_cour h/v_sig, C_acc sqrt(h/|a|) (if a ≠ 0), f_orb 2π/Ω (if the point masses pull,
/// Ω² = Σ G M/(d² + ε²)^{3/2}) and dt_max, ties going to the first.
pub(super) fn desired_step<const D: usize>(
    cfg: &SimulationConfig,
    smoothing_length: f64,
    acceleration: &Vector<D>,
    signal_speed: f64,
    omega_squared: f64,
) -> (f64, Criterion) {
    let h = smoothing_length;
    let mut best = (
        cfg.courant * h / signal_speed.max(1e-300),
        Criterion::Courant,
    );
    let a = acceleration.norm();
    if a > 0.0 {
        let dt = cfg.acceleration_factor * (h / a).sqrt();
        if dt < best.0 {
            best = (dt, Criterion::Acceleration);
        }
    }
    if omega_squared > 0.0 {
        let dt = cfg.orbit_fraction * 2.0 * PI / omega_squared.sqrt();
        if dt < best.0 {
            best = (dt, Criterion::OrbitFraction);
        }
    }
    if cfg.dt_max < best.0 {
        best = (cfg.dt_max, Criterion::DtMax);
    }
    best
}

impl<const D: usize> Simulation<D> {
    pub(super) fn tick_length(&self) -> f64 {
        self.config.dt_max / (1u64 << self.levels) as f64
    }

    pub(super) fn step_ticks(&self, level: u32) -> u64 {
        1u64 << (self.levels - level)
    }

    /// The deepest level the run may take: `level_cap` (by default
    /// [`super::DEFAULT_LEVEL_CAP`], or `max_levels` if that is deeper), and no deeper than
    /// the grid whose current block still ends below 2^53 ticks (so that every tick is
    /// exact in f64).
    fn deepest_allowed(&self) -> u32 {
        let cap = self
            .config
            .level_cap
            .unwrap_or(super::DEFAULT_LEVEL_CAP.max(self.config.max_levels));
        let blocks = self.tick / self.step_ticks(0) + 1;
        let mut depth = self.levels;
        while depth < cap
            && blocks
                .checked_mul(1u64 << (depth + 1))
                .is_some_and(|end| end < 1u64 << 53)
        {
            depth += 1;
        }
        depth
    }

    /// Deepens the tick grid, if it must, so that its smallest step is not above `want`:
    /// every tick count (the clock, each particle's and body's step start) is multiplied
    /// by 2^k, which leaves every time and step length the same f64 (a power-of-two
    /// scaling of both factors of tick × dt_max / 2^L commutes with rounding). Returns the
    /// smallest step allowed if `want` is below it.
    pub(super) fn deepen_for(&mut self, want: f64) -> Result<(), f64> {
        let dt_max = self.config.dt_max;
        if want >= self.tick_length() || want.is_nan() {
            return Ok(());
        }
        let deepest = self.deepest_allowed();
        let need = (dt_max / want).log2().ceil().max(0.0) as u32;
        // (The ceiling of the logarithm may fall one short where dt_max/want is a power of
        // two within rounding; the loop below settles it on the tick lengths themselves.)
        let mut to = need.max(self.levels).min(deepest);
        while to < deepest && dt_max / (1u64 << to) as f64 > want {
            to += 1;
        }
        let dt_min = dt_max / (1u64 << to) as f64;
        if want < dt_min {
            return Err(dt_min);
        }
        let k = to - self.levels;
        self.tick <<= k;
        self.step_start.iter_mut().for_each(|s| *s <<= k);
        for b in self.bodies.iter_mut().flatten() {
            b.step_start <<= k;
        }
        self.levels = to;
        Ok(())
    }

    /// Refuses to start block `block` (1-based) if its end would be 2^53 ticks or more,
    /// where ticks stop being exact in f64.
    pub(super) fn check_clock(&self, block: u64) -> Result<(), SphError> {
        match block.checked_mul(self.step_ticks(0)) {
            Some(end) if end < 1u64 << 53 => Ok(()),
            _ => Err(SphError::ClockExhausted {
                blocks: block,
                levels: self.levels,
            }),
        }
    }

    /// The block level for a desired step `want` of something now on level `current`: the
    /// smallest l with dt_max / 2^l <= want (at most the grid's depth, which
    /// [`Self::deepen_for`] has made deep enough), and, after the first
    /// step, a larger step only where the clock is aligned to it.
    pub(super) fn level_for(&self, want: f64, current: u32, initial: bool) -> u32 {
        let mut l = ((self.config.dt_max / want).log2().ceil().max(0.0) as u32).min(self.levels);
        if !initial {
            while l < current && !self.tick.is_multiple_of(self.step_ticks(l)) {
                l += 1;
            }
        }
        l
    }

    /// Chooses new levels for `active` from their desired steps.
    pub(super) fn assign_levels(
        &mut self,
        active: &[u32],
        dt: &[f64],
        initial: bool,
    ) -> Result<(), SphError> {
        // Each particle's level without the limits (alignment, global steps), to count
        // the steps they shortened.
        let mut natural = Vec::with_capacity(active.len());
        for (k, &i) in active.iter().enumerate() {
            let i = i as usize;
            let want = dt[k];
            if let Err(dt_min) = self.deepen_for(want) {
                let p = &self.particles;
                return Err(SphError::TimeStepTooSmall {
                    particle: i,
                    dt: want,
                    dt_min,
                    state: format!(
                        "id {}, |r| = {:.4e}, h = {:.4e}, |v| = {:.4e}, |a| = {:.4e}, v_sig = {:.4e}, {} neighbours in 2h (code units)",
                        p.id[i],
                        p.position[i].norm(),
                        p.smoothing_length[i],
                        p.velocity[i].norm(),
                        p.acceleration[i].norm(),
                        p.signal_speed[i],
                        p.neighbour_count[i]
                    ),
                });
            }
            let unheld = self.level_for(want, self.level[i], true);
            self.level[i] = self.level_for(want, self.level[i], initial);
            natural.push(unheld);
        }
        if self.config.stepping == TimeStepping::Global {
            let bodies = self.bodies.iter().flatten().map(|b| b.level);
            let deepest = self.level.iter().copied().chain(bodies).max().unwrap_or(0);
            self.level.iter_mut().for_each(|l| *l = deepest);
            for b in self.bodies.iter_mut().flatten() {
                b.level = deepest;
            }
        }
        let held = active
            .iter()
            .zip(&natural)
            .filter(|&(&i, &unheld)| self.level[i as usize] > unheld)
            .count();
        self.stats.step_criteria.held_by_level_limits += held as u64;
        Ok(())
    }

    pub(super) fn open_kick(&mut self, i: usize) {
        let dt = self.step_ticks(self.level[i]) as f64 * self.tick_length();
        self.velocity_half[i] =
            self.particles.velocity[i] + self.particles.acceleration[i] * (0.5 * dt);
    }
}

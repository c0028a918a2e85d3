//! Kick-drift-kick leapfrog with individual block time steps.
//!
//! Time is counted in integer ticks; a particle on level l takes steps of
//! Δt_l = dt_max / 2^l = 2^(L−l) ticks, always aligned so that all particles are
//! synchronised at every multiple of dt_max. L, the depth of the tick grid, starts at
//! `max_levels` and deepens by itself when a particle needs a shorter step than dt_max/2^L
//! (up to `level_cap`, if set): every tick count is then multiplied by the same power of
//! two, which leaves every time and step in f64 the same number to the last bit, so a run
//! that deepens is the run that started deep enough. One call of
//! [`Simulation::advance_block`] advances the whole system by dt_max.
//!
//! A particle's step from t₀ to t₀ + Δt:
//! 1. opening kick at t₀: v_½ = v(t₀) + a(t₀) Δt/2;
//! 2. drift (with every other particle, at each substep): r += v_½ δt;
//! 3. at t₀ + Δt the particle is *active*: h, ρ, ∇v, the switch and the forces are
//!    recomputed with the neighbours' predicted velocities v_j = v_½,j + a_j (t − t_mid,j)
//!    and their last ρ_j, P_j, h_j (inactive particles are predicted, not recomputed);
//! 4. closing kick: v(t₀ + Δt) = v_½ + a(t₀ + Δt) Δt/2, then a new level from
//!    dt_i = min(C_cour h_i / v_sig,i, C_acc sqrt(h_i/|a_i|), f_orb 2π/Ω_K,i).
//!
//! A particle may move to a smaller step at any step end, and to a larger one only where
//! the new step is aligned. In `Global` mode every particle takes the smallest step.

mod accretion;
mod point_masses;
mod renumbering;
mod schedule;
mod sph_step;
mod stats;
mod substeps;

use crate::Vector;
use crate::boundary::Domain;
use crate::eos::SoundSpeed;
use crate::error::{SphError, check_range};
use crate::forces::{PairForm, ViscosityTerms};
use crate::gravity::{Body, PointMass};
use crate::kernel::Kernel;
use crate::neighbours::Tree;
use crate::particles::{PairFactors, Particles};
use crate::switch::{SwitchContext, ViscositySwitch};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use accretion::Accretion;
pub use stats::{PhaseSeconds, StepCriteria, StepStats};

/// Global or individual (block) time steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeStepping {
    /// Every particle takes the smallest step any particle needs.
    Global,
    /// Individual power-of-two steps.
    Block,
}

/// How the point masses' pull on the gas enters the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointMassForces {
    /// In the particle's own kicks, summed with the SPH acceleration: one kick-drift-kick
    /// per particle step, whose length every criterion sets (the orbit fraction and the
    /// acceleration criterion on the total acceleration included).
    InStep,
    /// Substepped inside each SPH step (impulse multiple time stepping, RESPA: Tuckerman,
    /// Berne & Martyna 1992; as Phantom's `substepping.F90`, Price et al. 2018, Sect. 2.3.3):
    /// the SPH acceleration kicks at the step's two ends, and the point masses' pull is
    /// integrated inside the step by kick-drift-kick substeps of 2^k ticks each, as many as
    /// the orbit fraction asks. The SPH step is set by the Courant condition and the
    /// acceleration criterion on the SPH acceleration alone. See `substeps`. The default:
    /// on Table 2's ring it takes a ninth of the updates and moves ν_eff less than halving
    /// every step criterion does (docs/performance.md).
    #[default]
    Substepped,
}

/// The signal speed v_sig,i of the Courant condition dt = C_cour h_i / v_sig,i.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CourantSignal {
    /// max_j [c_i + c_j − 3 min(0, v_ij·r̂_ij)] (Monaghan 1997), ≈ 2c in a smooth flow.
    Monaghan,
    /// c_i + β max(0, max_j (−v_ij·r̂_ij)): Phantom's (Price et al. 2018, Eq. 41 with Eq. 73,
    /// `vsigi = max(vwavei − beta*projv, 0)`), ≈ c in a smooth flow. Phantom lets a particle
    /// whose neighbours all recede fall below c_i; here it never does. The default.
    #[default]
    Phantom,
}

/// Numerical and physical parameters of a run.
#[derive(Debug, Clone)]
pub struct SimulationConfig {
    pub kernel: Kernel,
    /// Target neighbour number inside 2h.
    pub neighbours: f64,
    /// Pressure forces on or off (AV uses the sound speed either way).
    pub pressure: bool,
    pub sound_speed: SoundSpeed,
    pub alpha: f64,
    pub beta: f64,
    /// If true, a particle's AV multiplier is zero where its kernel ∇·v > 0.
    pub av_only_where_converging: bool,
    /// Courant factor on h/v_sig.
    pub courant: f64,
    /// Factor on sqrt(h/|a|).
    pub acceleration_factor: f64,
    /// Largest fraction of the local Keplerian period in one step.
    pub orbit_fraction: f64,
    /// Longest step, and the synchronisation interval (code units).
    pub dt_max: f64,
    /// Block levels below dt_max that the tick grid starts with (the smallest step is
    /// dt_max / 2^max_levels until a particle needs a shorter one; the grid then deepens).
    pub max_levels: u32,
    /// The deepest level a particle may take: a step shorter than dt_max / 2^level_cap
    /// stops the run with an error. `None`: [`DEFAULT_LEVEL_CAP`] (or `max_levels` where
    /// that is deeper). Either way no deeper than the tick grid stays exact (times are
    /// integer ticks converted to f64, exact below 2^53 ticks).
    pub level_cap: Option<u32>,
    pub stepping: TimeStepping,
    /// Where the point masses' pull is integrated: in the SPH step or in substeps of it.
    pub point_mass_forces: PointMassForces,
    /// The Courant condition's signal speed.
    pub courant_signal: CourantSignal,
    /// Relative tolerance of the h iteration.
    pub h_tolerance: f64,
    /// Lower and upper corners of a box periodic along every axis (D values each); `None`
    /// for open space.
    pub periodic_box: Option<(Vec<f64>, Vec<f64>)>,
    /// How a pair's AV is written (the switch chooses the rest of the pair form): the
    /// paper's Monaghan-Gingold Π_ij (the default) or Phantom's signal-speed halves.
    pub viscosity_terms: ViscosityTerms,
    /// Renumber the particles in spatial order (the leaf order of a tree over their
    /// positions) at the start of every block, so that neighbours in space stay neighbours
    /// in memory as the disc shears. A particle's identity is kept in `Particles::id`.
    pub spatial_reorder: bool,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            kernel: Kernel::CubicSpline,
            neighbours: 50.0,
            pressure: true,
            sound_speed: SoundSpeed::Uniform { sound_speed: 0.0 },
            alpha: 1.0,
            beta: 2.0,
            av_only_where_converging: false,
            courant: 0.3,
            acceleration_factor: 0.3,
            orbit_fraction: 1.0 / 200.0,
            dt_max: 1.0,
            max_levels: 16,
            level_cap: None,
            stepping: TimeStepping::Block,
            point_mass_forces: PointMassForces::Substepped,
            courant_signal: CourantSignal::Phantom,
            h_tolerance: 1e-6,
            periodic_box: None,
            viscosity_terms: ViscosityTerms::MonaghanGingold,
            spatial_reorder: true,
        }
    }
}

impl SimulationConfig {
    /// Checks every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), SphError> {
        let n = self.neighbours;
        check_range("neighbours", n, (2.0..=1000.0).contains(&n), "[2, 1000]")?;
        check_range(
            "alpha",
            self.alpha,
            (0.0..=10.0).contains(&self.alpha),
            "[0, 10]",
        )?;
        check_range(
            "beta",
            self.beta,
            (0.0..=20.0).contains(&self.beta),
            "[0, 20]",
        )?;
        let c = self.courant;
        check_range("courant", c, c > 0.0 && c <= 1.0, "(0, 1]")?;
        let a = self.acceleration_factor;
        check_range("acceleration_factor", a, a > 0.0 && a <= 1.0, "(0, 1]")?;
        let f = self.orbit_fraction;
        check_range("orbit_fraction", f, f > 0.0 && f <= 0.5, "(0, 0.5]")?;
        check_range("dt_max", self.dt_max, self.dt_max > 0.0, "(0, ∞)")?;
        let l = self.max_levels as f64;
        check_range("max_levels", l, (0.0..=40.0).contains(&l), "[0, 40]")?;
        if let Some(cap) = self.level_cap {
            let c = cap as f64;
            check_range(
                "level_cap",
                c,
                c >= l && cap <= MAX_DEPTH,
                "[max_levels, 52]",
            )?;
        }
        let t = self.h_tolerance;
        check_range("h_tolerance", t, t > 0.0 && t < 0.1, "(0, 0.1)")?;
        self.sound_speed.validate()
    }
}

/// The deepest tick grid: 2^52 ticks per dt_max, so that one block's ticks are exact in f64.
pub(crate) const MAX_DEPTH: u32 = 52;

/// The deepest level without a `level_cap`: 30 levels below dt_max, the span of Phantom's
/// individual steps (a step of 1e-9 dt_max is a particle in trouble, not a step to take).
pub const DEFAULT_LEVEL_CAP: u32 = 30;

/// The domain a configuration asks for, checked against the dimension.
pub(crate) fn domain_of<const D: usize>(config: &SimulationConfig) -> Result<Domain<D>, SphError> {
    let Some((lower, upper)) = &config.periodic_box else {
        return Ok(Domain::open());
    };
    if lower.len() != D || upper.len() != D {
        return Err(SphError::InvalidParameter {
            name: "periodic_box",
            value: format!("{} and {} values", lower.len(), upper.len()),
            allowed: "one value per dimension in each corner",
        });
    }
    Domain::periodic(
        Vector::<D>::from_column_slice(lower),
        Vector::<D>::from_column_slice(upper),
    )
}

/// A running simulation.
pub struct Simulation<const D: usize> {
    pub particles: Particles<D>,
    pub point_masses: Vec<PointMass>,
    pub(crate) config: SimulationConfig,
    pub(crate) switch: Box<dyn ViscositySwitch<D>>,
    pub(crate) tick: u64,
    /// The depth L of the tick grid: dt_max is 2^L ticks (see the module's notes).
    pub(crate) levels: u32,
    pub(crate) level: Vec<u32>,
    pub(crate) step_start: Vec<u64>,
    pub(crate) velocity_half: Vec<Vector<D>>,
    pub(crate) predicted: Vec<Vector<D>>,
    pub(crate) neighbours: Vec<Vec<u32>>,
    /// What a pair term reads of particle i (m_i/ρ_i, P_i/(Ω_i ρ_i²), 1/h_i, h_i, ρ_i, c_i,
    /// m_i, f_i) as of its last density and switch (see [`NeighbourView`]), set with ρ so
    /// that a substep costs O(active), not O(N).
    pub(crate) pair_factors: Vec<PairFactors>,
    /// dh_i/dt over particle i's last step in this block (zero before its first): the
    /// first guess of its next density solve extrapolates h along it over the step that
    /// ends there. Reset at every block, so that a block's arithmetic depends only on the
    /// state at its start, which a checkpoint holds.
    pub(crate) smoothing_length_rate: Vec<f64>,
    pub(crate) tree: Tree<D>,
    pub(crate) refits_since_build: u32,
    pub(crate) stats: StepStats,
    pub(crate) accreted: Vec<Accretion<D>>,
    /// Per point mass, its state if it is integrated as a body (`None`: prescribed motion).
    pub(crate) bodies: Vec<Option<Body<D>>>,
    pub(crate) domain: Domain<D>,
    /// With [`PointMassForces::Substepped`] (empty otherwise): each particle's substep
    /// level (at least its level, fixed over each SPH step), ...
    pub(crate) substep_level: Vec<u32>,
    /// ... its SPH acceleration at the end of its last SPH step, ...
    pub(crate) hydro_acceleration: Vec<Vector<D>>,
    /// ... and the point masses' pull on it at the end of its last substep.
    pub(crate) external_acceleration: Vec<Vector<D>>,
}

impl<const D: usize> Simulation<D> {
    /// Validates the configuration, computes the initial SPH state of every particle and the
    /// first time steps.
    pub fn new(
        particles: Particles<D>,
        point_masses: Vec<PointMass>,
        config: SimulationConfig,
        mut switch: Box<dyn ViscositySwitch<D>>,
    ) -> Result<Self, SphError> {
        config.validate()?;
        for m in &point_masses {
            m.validate::<D>()?;
        }
        let domain = domain_of::<D>(&config)?;
        let mut particles = particles;
        for x in particles.position.iter_mut() {
            *x = domain.wrap(x);
        }
        let n = particles.len();
        switch.init(n);
        let levels = config.max_levels;
        let mut sim = Self {
            velocity_half: particles.velocity.clone(),
            predicted: particles.velocity.clone(),
            particles,
            point_masses: point_masses.clone(),
            config,
            switch,
            tick: 0,
            levels,
            level: vec![0; n],
            step_start: vec![0; n],
            neighbours: vec![Vec::new(); n],
            pair_factors: vec![PairFactors::default(); n],
            smoothing_length_rate: vec![0.0; n],
            tree: Tree::default(),
            refits_since_build: 0,
            stats: StepStats::default(),
            accreted: vec![Accretion::default(); point_masses.len()],
            bodies: point_masses.iter().map(Body::of).collect(),
            domain,
            substep_level: Vec::new(),
            hydro_acceleration: Vec::new(),
            external_acceleration: Vec::new(),
        };
        if sim.config.point_mass_forces == PointMassForces::Substepped {
            sim.substep_level = vec![0; n];
            sim.hydro_acceleration = vec![Vector::zeros(); n];
            sim.external_acceleration = vec![Vector::zeros(); n];
            sim.start_substepped()?;
            return Ok(sim);
        }
        let all: Vec<u32> = (0..n as u32).collect();
        let dt = sim.compute(&all, &vec![0.0; n], false)?.step;
        let bodies = sim.integrated_bodies();
        let body_dt = sim.body_accelerations(&bodies);
        let (all, dt) = sim.accrete_among(all, dt);
        sim.assign_body_levels(&bodies, &body_dt, true)?;
        sim.assign_levels(&all, &dt, true)?;
        for &i in &all {
            sim.open_kick(i as usize);
        }
        for &k in &bodies {
            sim.open_body_kick(k);
        }
        Ok(sim)
    }

    /// The depth of the tick grid now: the smallest step is dt_max / 2^depth.
    pub fn tick_grid_depth(&self) -> u32 {
        self.levels
    }

    /// Current time (code units).
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.tick_length()
    }

    /// The configuration the run uses.
    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    /// Work done so far.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Name of the AV switch.
    pub fn switch_name(&self) -> &str {
        self.switch.name()
    }

    /// Gas accreted by each point mass (in the order of `point_masses`).
    pub fn accreted(&self) -> &[Accretion<D>] {
        &self.accreted
    }

    /// Per point mass (in the order of `point_masses`), its state if it is integrated as a
    /// body; its current mass is `point_masses[k].mass`.
    pub fn bodies(&self) -> &[Option<Body<D>>] {
        &self.bodies
    }

    /// Where each point mass is now: an integrated body's drifted position, else its
    /// prescribed position at the current time.
    pub fn point_mass_positions(&self) -> Vec<Vector<D>> {
        let t = self.time();
        self.point_masses
            .iter()
            .zip(&self.bodies)
            .map(|(m, b)| b.map_or_else(|| m.position::<D>(t), |b| b.position))
            .collect()
    }

    /// Block level of each particle (0 = dt_max).
    pub fn levels(&self) -> &[u32] {
        &self.level
    }

    /// Each particle's substep level with substepped point-mass forces (at least its level);
    /// empty otherwise.
    pub fn substep_levels(&self) -> &[u32] {
        &self.substep_level
    }

    /// Symmetric neighbour lists, valid at a synchronisation point for every particle.
    pub fn neighbour_lists(&self) -> &[Vec<u32>] {
        &self.neighbours
    }

    /// Advances every particle by exactly dt_max; all are synchronised on return.
    pub fn advance_block(&mut self) -> Result<(), SphError> {
        self.advance_block_observed(&mut |_, _| {})
    }

    /// As [`Self::advance_block`], calling `observe(self, active)` after every substep, when
    /// the active particles have fresh h, ρ, gradients, switch values and accelerations (and
    /// have been kicked to the substep's end). For time series finer than dt_max.
    pub fn advance_block_observed(
        &mut self,
        observe: &mut dyn FnMut(&Self, &[u32]),
    ) -> Result<(), SphError> {
        if self.config.spatial_reorder {
            self.reorder_spatially();
        }
        self.smoothing_length_rate.fill(0.0);
        if self.config.point_mass_forces == PointMassForces::Substepped {
            return self.advance_block_substepped(observe);
        }
        // The block's end, counted in blocks: the grid may deepen within it.
        let block = self.tick / self.step_ticks(0) + 1;
        self.check_clock(block)?;
        while self.tick < block * self.step_ticks(0) {
            let end = block * self.step_ticks(0);
            let clock = std::time::Instant::now();
            // The next substep ends where the earliest particle's step ends. (On the block
            // grid that is the deepest level's step, unless accretion just removed the only
            // particle on that level mid-step.)
            let next_end = (0..self.particles.len())
                .map(|i| self.step_start[i] + self.step_ticks(self.level[i]))
                .chain(
                    self.bodies
                        .iter()
                        .flatten()
                        .map(|b| b.step_start + self.step_ticks(b.level)),
                )
                .min()
                .unwrap_or(end);
            let delta = next_end.min(end) - self.tick;
            self.drift(delta as f64 * self.tick_length());
            self.tick += delta;
            let tick = self.tick;
            let active: Vec<u32> = (0..self.particles.len() as u32)
                .filter(|&i| {
                    self.step_start[i as usize] + self.step_ticks(self.level[i as usize]) == tick
                })
                .collect();
            // Predicted velocities of all particles at the current time.
            let tl = self.tick_length();
            // (Written in place: a substep with few active particles should not allocate
            // an array of all of them.)
            let mut pred = std::mem::take(&mut self.predicted);
            pred.resize(self.particles.len(), Vector::zeros());
            pred.par_iter_mut().enumerate().for_each(|(j, v)| {
                let step = self.step_ticks(self.level[j]) as f64;
                let t_mid = self.step_start[j] as f64 + 0.5 * step;
                *v = self.velocity_half[j]
                    + self.particles.acceleration[j] * ((tick as f64 - t_mid) * tl);
            });
            self.predicted = pred;
            self.stats.phase_seconds.drift_and_predict += clock.elapsed().as_secs_f64();
            let dts: Vec<f64> = active
                .iter()
                .map(|&i| self.step_ticks(self.level[i as usize]) as f64 * tl)
                .collect();
            let new_dt = self.compute(&active, &dts, false)?.step;
            // Closing kick with the new acceleration.
            for (k, &i) in active.iter().enumerate() {
                let i = i as usize;
                self.particles.velocity[i] =
                    self.velocity_half[i] + self.particles.acceleration[i] * (0.5 * dts[k]);
            }
            let (bodies, body_dt) = self.close_body_steps();
            let (active, new_dt) = self.accrete_among(active, new_dt);
            self.assign_body_levels(&bodies, &body_dt, false)?;
            self.assign_levels(&active, &new_dt, false)?;
            for &i in &active {
                self.step_start[i as usize] = self.tick;
                self.open_kick(i as usize);
            }
            for &k in &bodies {
                self.open_body_kick(k);
            }
            observe(self, &active);
        }
        Ok(())
    }

    /// Drifts every particle and integrated body by `dt` with the velocity it drifts with
    /// (wrapped into a periodic box).
    fn drift(&mut self, dt: f64) {
        let domain = self.domain;
        self.particles
            .position
            .par_iter_mut()
            .zip(self.velocity_half.par_iter())
            .for_each(|(x, v)| {
                *x += v * dt;
                if domain.period.is_some() {
                    *x = domain.wrap(x);
                }
            });
        for b in self.bodies.iter_mut().flatten() {
            b.position += b.velocity_half * dt;
        }
    }

    /// Recomputes h, ρ, the gradients, the switch and the accelerations of every particle at
    /// the current (synchronised) time without moving anything, so that a snapshot's
    /// gradients of the acceleration are those of the current accelerations. For measuring
    /// switch values on a snapshot; time steps and levels are left as they are. Every
    /// gradient estimate is computed, whatever the switch needs.
    pub fn refresh(&mut self) -> Result<(), SphError> {
        let n = self.particles.len();
        let all: Vec<u32> = (0..n as u32).collect();
        self.predicted = self.particles.velocity.clone();
        self.compute(&all, &vec![0.0; n], true)?;
        Ok(())
    }

    /// The pair form of the run's AV: the switch's, with the terms the configuration sets.
    pub(crate) fn pair_form(&self) -> PairForm {
        PairForm {
            terms: self.config.viscosity_terms,
            ..self.switch.pair_form()
        }
    }

    /// The context a switch sees, for measuring switch values on a snapshot.
    pub fn switch_context(&self) -> SwitchContext<'_, D> {
        SwitchContext {
            particles: &self.particles,
            velocity: &self.predicted,
            neighbours: &self.neighbours,
            time: self.time(),
            domain: self.domain,
        }
    }

    /// Kinetic plus point-mass potential energy of the gas (no thermal or self energy),
    /// at a synchronisation point.
    pub fn mechanical_energy(&self) -> f64 {
        let centres = self.point_mass_positions();
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                let pot: f64 = self
                    .point_masses
                    .iter()
                    .zip(&centres)
                    .map(|(m, c)| m.potential(&p.position[i], c))
                    .sum();
                p.mass[i] * (0.5 * p.velocity[i].norm_squared() + pot)
            })
            .sum()
    }
}

//! What a run counts: substeps, particle updates, interactions, the AV dissipation, the
//! wall time of each phase and which time-step criterion set each step.

use serde::{Deserialize, Serialize};

/// Work counters, for benchmarks and reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepStats {
    /// Substeps taken (force evaluations of some active set).
    pub substeps: u64,
    /// Particle updates: sum over substeps of the number of active particles (SPH step
    /// ends).
    pub particle_updates: u64,
    /// With substepped point-mass forces, the particle substeps of the point masses' pull:
    /// the sum over substeps of the particles whose substep ends (each one evaluation of
    /// the pull and two half kicks, no neighbours); 0 without substeps.
    #[serde(default)]
    pub point_mass_substeps: u64,
    /// Neighbour interactions in the force loop (pairs visited by active particles).
    pub interactions: u64,
    /// Energy dissipated by AV, ∫ Σ m_i du_i/dt dt (code units).
    pub av_dissipated: f64,
    /// Wall time per phase (seconds), summed over threads' common wall clock; carried
    /// across checkpoints.
    pub phase_seconds: PhaseSeconds,
    /// Which criterion set each particle step's length (counted at each step's end, for the
    /// step that follows).
    pub step_criteria: StepCriteria,
    /// Particle updates that `phase_seconds` does not cover: those before a resume from a
    /// checkpoint that kept no timings (0 for a run timed throughout). The run's speed is
    /// (particle_updates − untimed_updates) / Σ phase_seconds.
    pub untimed_updates: u64,
}

/// How many particle steps each time-step criterion set: the desired step is the smallest
/// of C_cour h/v_sig, C_acc sqrt(h/|a|), f_orb 2π/Ω_K and dt_max (ties go to the first
/// named); the level is then the largest power-of-two step not above it, unless a level
/// limit holds the particle on a shorter one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepCriteria {
    /// C_cour h/v_sig (`courant`).
    pub courant: u64,
    /// C_acc sqrt(h/|a|) (`acceleration_factor`).
    pub acceleration: u64,
    /// f_orb 2π/Ω_K (`orbit_fraction`).
    pub orbit_fraction: u64,
    /// The longest step, dt_max.
    pub dt_max: u64,
    /// Of all the above, the steps that a level limit made shorter than their criterion
    /// asked: a larger step waits until the clock is aligned with it, and in global
    /// stepping every particle takes the smallest step of all.
    pub held_by_level_limits: u64,
}

impl StepCriteria {
    /// The counters in the order of [`StepCriteria::NAMES`].
    pub fn as_array(&self) -> [u64; 5] {
        [
            self.courant,
            self.acceleration,
            self.orbit_fraction,
            self.dt_max,
            self.held_by_level_limits,
        ]
    }

    /// The names of the counters.
    pub const NAMES: [&'static str; 5] = [
        "courant",
        "acceleration",
        "orbit_fraction",
        "dt_max",
        "held_by_level_limits",
    ];

    /// The inverse of [`StepCriteria::as_array`].
    pub fn from_array(a: [u64; 5]) -> Self {
        let [
            courant,
            acceleration,
            orbit_fraction,
            dt_max,
            held_by_level_limits,
        ] = a;
        Self {
            courant,
            acceleration,
            orbit_fraction,
            dt_max,
            held_by_level_limits,
        }
    }

    /// Steps counted (each step is set by exactly one of the four criteria).
    pub fn steps(&self) -> u64 {
        self.courant + self.acceleration + self.orbit_fraction + self.dt_max
    }

    /// `part` over [`Self::steps`] (0 before any step).
    pub fn share(&self, part: u64) -> f64 {
        part as f64 / self.steps().max(1) as f64
    }

    /// Counts one step set by `criterion`.
    pub(super) fn count(&mut self, criterion: Criterion) {
        match criterion {
            Criterion::Courant => self.courant += 1,
            Criterion::Acceleration => self.acceleration += 1,
            Criterion::OrbitFraction => self.orbit_fraction += 1,
            Criterion::DtMax => self.dt_max += 1,
        }
    }

    /// The counts accumulated since `earlier`.
    pub fn since(&self, earlier: &Self) -> Self {
        let (a, b) = (self.as_array(), earlier.as_array());
        Self::from_array(std::array::from_fn(|k| a[k] - b[k]))
    }
}

/// The criterion that set a desired step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Criterion {
    Courant,
    Acceleration,
    OrbitFraction,
    DtMax,
}

/// Where the wall time of the force computation goes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseSeconds {
    pub drift_and_predict: f64,
    pub tree: f64,
    pub density: f64,
    pub neighbour_lists: f64,
    pub gradients: f64,
    pub switch: f64,
    pub forces: f64,
}

impl PhaseSeconds {
    /// The phase names, in the order of [`PhaseSeconds::as_array`].
    pub const NAMES: [&'static str; 7] = [
        "drift_and_predict",
        "tree",
        "density",
        "neighbour_lists",
        "gradients",
        "switch",
        "forces",
    ];

    /// The seconds of each phase, in the order of [`PhaseSeconds::NAMES`].
    pub fn as_array(&self) -> [f64; 7] {
        [
            self.drift_and_predict,
            self.tree,
            self.density,
            self.neighbour_lists,
            self.gradients,
            self.switch,
            self.forces,
        ]
    }

    /// The inverse of [`PhaseSeconds::as_array`] (for reading a run record back).
    pub fn from_array(a: [f64; 7]) -> Self {
        let [
            drift_and_predict,
            tree,
            density,
            neighbour_lists,
            gradients,
            switch,
            forces,
        ] = a;
        Self {
            drift_and_predict,
            tree,
            density,
            neighbour_lists,
            gradients,
            switch,
            forces,
        }
    }
}

//! The particle state, stored as a structure of arrays indexed by particle number.
//! Indices change when particles are accreted (removed) by a point mass and when the engine
//! puts them back in spatial order (see [`crate::SimulationConfig::spatial_reorder`]); `id`
//! is the particle's number in the initial conditions and never changes, so diagnostics can
//! follow a particle through a run.

use crate::error::{SphError, check_range};
use crate::{Matrix, Vector};

/// Positions, velocities and the SPH fields of every particle.
#[derive(Debug, Clone)]
pub struct Particles<const D: usize> {
    /// Index of the particle in the initial conditions (stable through accretion).
    pub id: Vec<u32>,
    /// Position r_i (au).
    pub position: Vec<Vector<D>>,
    /// Velocity v_i at the particle's last synchronisation (code units).
    pub velocity: Vec<Vector<D>>,
    /// Mass m_i (M_sun).
    pub mass: Vec<f64>,
    /// Smoothing length h_i (au); the kernel support is 2h_i.
    pub smoothing_length: Vec<f64>,
    /// Density ρ_i by summation.
    pub density: Vec<f64>,
    /// Grad-h correction Ω_i = 1 + h_i/(D ρ_i) Σ_j m_j ∂W_ij/∂h_i.
    pub omega: Vec<f64>,
    /// Pressure P_i = c_i² ρ_i (zero when pressure forces are off).
    pub pressure: Vec<f64>,
    /// Sound speed c_i.
    pub sound_speed: Vec<f64>,
    /// Total acceleration a_i (hydro + point masses).
    pub acceleration: Vec<Vector<D>>,
    /// Rate of AV heating du_i/dt (code units), kept even for an isothermal gas.
    pub av_heating: Vec<f64>,
    /// Kernel estimate of the velocity gradient, G_ab = Σ_j (m_j/ρ_j)(v_j − v_i)_a ∂_b W_ij;
    /// zeros in a step whose switch does not read it (see
    /// [`crate::switch::ViscositySwitch::needs_kernel_gradients`]).
    pub velocity_gradient: Vec<Matrix<D>>,
    /// Linearly exact velocity gradient of Cullen & Dehnen (2010), Eq. (18); zeros unless
    /// the switch reads it.
    pub velocity_gradient_exact: Vec<Matrix<D>>,
    /// Linearly exact gradient of the acceleration, for d(∇·v)/dt in Cullen & Dehnen.
    pub acceleration_gradient_exact: Vec<Matrix<D>>,
    /// Maximum signal speed over the particle's neighbours.
    pub signal_speed: Vec<f64>,
    /// AV multiplier f_i supplied by the switch; a pair uses α (f_i + f_j)/2.
    pub av_multiplier: Vec<f64>,
    /// Number of neighbours inside the particle's own support 2h_i (itself excluded).
    pub neighbour_count: Vec<u32>,
}

impl<const D: usize> Particles<D> {
    /// Builds a particle set from positions, velocities and masses. The SPH fields are set
    /// by the first call to [`crate::Simulation::new`]; `initial_h` is a first guess only.
    pub fn new(
        position: Vec<Vector<D>>,
        velocity: Vec<Vector<D>>,
        mass: Vec<f64>,
        initial_h: f64,
    ) -> Result<Self, SphError> {
        let n = position.len();
        if velocity.len() != n || mass.len() != n {
            return Err(SphError::InvalidParameter {
                name: "particles",
                value: format!(
                    "{n} positions, {} velocities, {} masses",
                    velocity.len(),
                    mass.len()
                ),
                allowed: "equal lengths",
            });
        }
        if n == 0 {
            return Err(SphError::InvalidParameter {
                name: "particles",
                value: "0".into(),
                allowed: "at least one particle",
            });
        }
        for &m in &mass {
            check_range("mass", m, m > 0.0, "(0, ∞)")?;
        }
        check_range("initial_h", initial_h, initial_h > 0.0, "(0, ∞)")?;
        Ok(Self {
            id: (0..n as u32).collect(),
            position,
            velocity,
            mass,
            smoothing_length: vec![initial_h; n],
            density: vec![0.0; n],
            omega: vec![1.0; n],
            pressure: vec![0.0; n],
            sound_speed: vec![0.0; n],
            acceleration: vec![Vector::zeros(); n],
            av_heating: vec![0.0; n],
            velocity_gradient: vec![Matrix::zeros(); n],
            velocity_gradient_exact: vec![Matrix::zeros(); n],
            acceleration_gradient_exact: vec![Matrix::zeros(); n],
            signal_speed: vec![0.0; n],
            av_multiplier: vec![1.0; n],
            neighbour_count: vec![0; n],
        })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles (never, for a validated set).
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Renumbers the particles: the new particle k is the old particle `indices[k]`;
    /// particles not listed are dropped (the spatial renumbering passes a permutation).
    pub fn reindex(&mut self, indices: &[usize]) {
        self.renumber(&Renumbering::Gather(indices));
    }

    /// Applies `renumbering` to every per-particle array.
    pub fn renumber(&mut self, renumbering: &Renumbering) {
        let r = renumbering;
        r.apply(&mut self.id);
        r.apply(&mut self.position);
        r.apply(&mut self.velocity);
        r.apply(&mut self.mass);
        r.apply(&mut self.smoothing_length);
        r.apply(&mut self.density);
        r.apply(&mut self.omega);
        r.apply(&mut self.pressure);
        r.apply(&mut self.sound_speed);
        r.apply(&mut self.acceleration);
        r.apply(&mut self.av_heating);
        r.apply(&mut self.velocity_gradient);
        r.apply(&mut self.velocity_gradient_exact);
        r.apply(&mut self.acceleration_gradient_exact);
        r.apply(&mut self.signal_speed);
        r.apply(&mut self.av_multiplier);
        r.apply(&mut self.neighbour_count);
    }
}

/// A renumbering of the particles, applied alike to every per-particle array.
#[derive(Debug, Clone, Copy)]
pub enum Renumbering<'a> {
    /// The new particle k is the old particle `indices[k]` (those not listed are dropped):
    /// every array is copied anew.
    Gather(&'a [usize]),
    /// Removal of a few particles in place: each `(hole, source)` moves the particle at
    /// `source` (at or beyond `len`) into the slot `hole` (below `len`) of a removed one,
    /// then the arrays are cut to `len`. Costs O(removed), not O(N).
    FillHoles {
        moves: &'a [(usize, usize)],
        len: usize,
    },
}

impl Renumbering<'_> {
    /// Renumbers one per-particle array.
    pub fn apply<T: Clone>(&self, values: &mut Vec<T>) {
        match *self {
            Renumbering::Gather(indices) => reindex_by(values, indices),
            Renumbering::FillHoles { moves, len } => {
                for &(hole, source) in moves {
                    values.swap(hole, source);
                }
                values.truncate(len);
            }
        }
    }

    /// As a list: the new particle k is the old particle `indices()[k]` (a permutation's
    /// own list, not a copy).
    pub fn indices(&self, old_len: usize) -> std::borrow::Cow<'_, [usize]> {
        match *self {
            Renumbering::Gather(indices) => std::borrow::Cow::Borrowed(indices),
            Renumbering::FillHoles { moves, len } => {
                let mut indices: Vec<usize> = (0..old_len).collect();
                self.apply(&mut indices);
                debug_assert!(moves.iter().all(|&(h, s)| h < len && s >= len));
                std::borrow::Cow::Owned(indices)
            }
        }
    }
}

/// The removal of the particles flagged in `removed`, in place: the survivors at or beyond
/// the new count fill the removed ones' places below it, in order. Returns the moves
/// (hole, source) and the new count for [`Renumbering::FillHoles`], and each old particle's
/// new index (`u32::MAX` if removed).
pub fn removal_moves(removed: &[bool]) -> (Vec<(usize, usize)>, usize, Vec<u32>) {
    let n = removed.len();
    let len = n - removed.iter().filter(|&&gone| gone).count();
    let holes = (0..len).filter(|&k| removed[k]);
    let sources = (len..n).filter(|&k| !removed[k]);
    let moves: Vec<(usize, usize)> = holes.zip(sources).collect();
    let mut new_index: Vec<u32> = (0..n as u32)
        .map(|k| if removed[k as usize] { u32::MAX } else { k })
        .collect();
    for &(hole, source) in &moves {
        new_index[source] = hole as u32;
    }
    (moves, len, new_index)
}

/// The same renumbering for one per-particle array: the new `values[k]` is the old
/// `values[indices[k]]` (see [`Particles::reindex`]).
pub fn reindex_by<T: Clone>(values: &mut Vec<T>, indices: &[usize]) {
    *values = indices.iter().map(|&k| values[k].clone()).collect();
}

/// A permutation of particle indices that puts particles close in space close in memory
/// (the leaf order of a kd-tree), for cache locality of the neighbour loops. Apply it to the
/// initial conditions before building a [`crate::Simulation`]: particle indices carry no
/// physical meaning there yet.
pub fn spatial_order<const D: usize>(position: &[Vector<D>]) -> Vec<usize> {
    let h = vec![0.0; position.len()];
    crate::neighbours::Tree::build(position, &h)
        .order()
        .iter()
        .map(|&p| p as usize)
        .collect()
}

/// What the neighbour sums read of every particle: the state, the velocities predicted to
/// the current time, and the per-particle factors of the pair terms, computed once when a
/// particle's density is, rather than once per pair.
#[derive(Clone, Copy)]
pub struct NeighbourView<'a, const D: usize> {
    pub particles: &'a Particles<D>,
    pub velocity: &'a [Vector<D>],
    pub factors: &'a [PairFactors],
}

/// What a pair term reads of particle j besides its position and velocity, copied together
/// into one cache line (64 bytes) when j's density is computed, so that a neighbour costs
/// one memory access rather than one per field. It mirrors the fields of [`Particles`]
/// (the AV multiplier is copied when the switch sets it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(64))]
pub struct PairFactors {
    /// m_j/ρ_j.
    pub volume: f64,
    /// P_j/(Ω_j ρ_j²).
    pub pressure_term: f64,
    /// 1/h_j.
    pub inverse_h: f64,
    /// h_j.
    pub smoothing_length: f64,
    /// ρ_j.
    pub density: f64,
    /// c_j.
    pub sound_speed: f64,
    /// m_j.
    pub mass: f64,
    /// f_j, the switch's AV multiplier.
    pub av_multiplier: f64,
}

/// The [`PairFactors`] of particle `i`.
#[inline]
pub fn pair_factors<const D: usize>(p: &Particles<D>, i: usize) -> PairFactors {
    let rho = p.density[i];
    PairFactors {
        volume: p.mass[i] / rho,
        pressure_term: p.pressure[i] / (p.omega[i] * rho * rho),
        inverse_h: 1.0 / p.smoothing_length[i],
        smoothing_length: p.smoothing_length[i],
        density: rho,
        sound_speed: p.sound_speed[i],
        mass: p.mass[i],
        av_multiplier: p.av_multiplier[i],
    }
}

/// Divergence of a velocity-gradient tensor: ∇·v = tr G.
pub fn divergence<const D: usize>(g: &Matrix<D>) -> f64 {
    g.trace()
}

/// Magnitude of the curl from the antisymmetric part of the gradient tensor,
/// |∇×v| = sqrt(Σ_{a<b} (G_ab − G_ba)²); in 2D this is |∂_x v_y − ∂_y v_x|.
pub fn curl_magnitude<const D: usize>(g: &Matrix<D>) -> f64 {
    let mut s = 0.0;
    for a in 0..D {
        for b in (a + 1)..D {
            let c = g[(a, b)] - g[(b, a)];
            s += c * c;
        }
    }
    s.sqrt()
}

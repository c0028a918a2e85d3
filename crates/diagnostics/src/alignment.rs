//! Linear alignments of SPH particles (Cartwright & Stamatellos 2010, Sect. 6.2).
//!
//! For particle i, take its close neighbours j with |r_j − r_i| < f h_i (the paper: f = 0.5)
//! and give each point of the group local disc coordinates about r_i,
//! ξ = (r − r_i)·e_R (radial) and η = s (r − r_i)·e_φ (tangential), with e_R = r_i/|r_i|,
//! e_φ = ẑ × e_R and s = ±1 the sense of rotation (so that η > 0 is ahead of i). With at
//! least three points, the Pearson coefficient
//!
//!   cc = Σ (ξ − ξ̄)(η − η̄) / sqrt(Σ (ξ − ξ̄)² Σ (η − η̄)²)
//!
//! classifies i: cc > threshold is a *prograde* alignment (outer points ahead, the sense in
//! which a Keplerian shear drags a line of particles), cc < −threshold a *retrograde* one.
//! δA+ and δA− are the percentages of all particles in each class.
//!
//! The paper leaves open whether particle i itself counts among the "at least three points";
//! [`Membership`] implements both readings.

use rayon::prelude::*;
use sph_core::Vector;
use sph_core::neighbours::Tree;

/// Which points make up the group of particle i.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Membership {
    /// i and its close neighbours (at least two neighbours make three points).
    IncludeSelf,
    /// The close neighbours only (at least three of them).
    NeighboursOnly,
}

/// Parameters of the alignment measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignmentParams {
    /// Close neighbours lie within `radius_factor` h_i (the paper: 0.5).
    pub radius_factor: f64,
    /// |cc| above this is an alignment (the paper: 0.5).
    pub threshold: f64,
    pub membership: Membership,
}

impl Default for AlignmentParams {
    fn default() -> Self {
        Self {
            radius_factor: 0.5,
            threshold: 0.5,
            membership: Membership::IncludeSelf,
        }
    }
}

/// The percentages of particles in prograde and retrograde alignments.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Alignments {
    /// δA+ (% of all particles).
    pub prograde_percent: f64,
    /// δA− (% of all particles).
    pub retrograde_percent: f64,
    /// Particles whose group had enough points for a coefficient (% of all).
    pub measured_percent: f64,
}

/// Pearson correlation of ξ against η over `points` (ξ, η); `None` with fewer than three
/// points or a degenerate spread in either coordinate.
pub fn correlation(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (mut cxy, mut cxx, mut cyy) = (0.0, 0.0, 0.0);
    for &(x, y) in points {
        let (dx, dy) = (x - mx, y - my);
        cxy += dx * dy;
        cxx += dx * dx;
        cyy += dy * dy;
    }
    let denom = (cxx * cyy).sqrt();
    (denom > 0.0).then(|| cxy / denom)
}

/// The correlation coefficient of each particle's group (`None` where it has too few
/// points). `rotation_sense` is +1 for anticlockwise rotation seen from +z, −1 for clockwise.
/// Only the first two coordinates are used (the disc plane is z = 0).
pub fn coefficients<const D: usize>(
    position: &[Vector<D>],
    smoothing_length: &[f64],
    rotation_sense: f64,
    params: &AlignmentParams,
) -> Vec<Option<f64>> {
    let tree = Tree::build(position, smoothing_length);
    (0..position.len())
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(found, points): &mut (Vec<u32>, Vec<(f64, f64)>), i| {
                let xi = position[i];
                let radius = params.radius_factor * smoothing_length[i];
                found.clear();
                tree.gather(&xi, radius, found);
                // Sorted so that the sums run in the same order on any thread count.
                found.sort_unstable();
                let r = (xi[0] * xi[0] + xi[1] * xi[1]).sqrt();
                if r == 0.0 {
                    return None;
                }
                let (er_x, er_y) = (xi[0] / r, xi[1] / r);
                points.clear();
                for &j in found.iter() {
                    let j = j as usize;
                    if j == i && params.membership == Membership::NeighboursOnly {
                        continue;
                    }
                    let (dx, dy) = (position[j][0] - xi[0], position[j][1] - xi[1]);
                    let xi_r = dx * er_x + dy * er_y;
                    let eta = rotation_sense * (-dx * er_y + dy * er_x);
                    points.push((xi_r, eta));
                }
                correlation(points)
            },
        )
        .collect()
}

/// δA+ and δA− of a snapshot (see the module documentation).
pub fn alignments<const D: usize>(
    position: &[Vector<D>],
    smoothing_length: &[f64],
    rotation_sense: f64,
    params: &AlignmentParams,
) -> Alignments {
    let cc = coefficients(position, smoothing_length, rotation_sense, params);
    let n = cc.len().max(1) as f64;
    let count = |f: &dyn Fn(f64) -> bool| cc.iter().flatten().filter(|&&c| f(c)).count() as f64;
    Alignments {
        prograde_percent: 100.0 * count(&|c| c > params.threshold) / n,
        retrograde_percent: 100.0 * count(&|c| c < -params.threshold) / n,
        measured_percent: 100.0 * cc.iter().flatten().count() as f64 / n,
    }
}

/// The sense of rotation of a disc from its total angular momentum about z: +1 anticlockwise.
pub fn rotation_sense<const D: usize>(position: &[Vector<D>], velocity: &[Vector<D>]) -> f64 {
    let lz: f64 = position
        .iter()
        .zip(velocity)
        .map(|(x, v)| x[0] * v[1] - x[1] * v[0])
        .sum();
    if lz >= 0.0 { 1.0 } else { -1.0 }
}

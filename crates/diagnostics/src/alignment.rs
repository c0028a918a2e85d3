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
    fractions(&cc, params.threshold)
}

/// δA+ and δA− from each particle's coefficient (`None`: too few points), |cc| above
/// `threshold` being an alignment.
pub fn fractions(cc: &[Option<f64>], threshold: f64) -> Alignments {
    let n = cc.len().max(1) as f64;
    let count = |f: &dyn Fn(f64) -> bool| cc.iter().flatten().filter(|&&c| f(c)).count() as f64;
    Alignments {
        prograde_percent: 100.0 * count(&|c| c > threshold) / n,
        retrograde_percent: 100.0 * count(&|c| c < -threshold) / n,
        measured_percent: 100.0 * cc.iter().flatten().count() as f64 / n,
    }
}

/// Smoothing lengths set by an exact neighbour count: 2h_i is the distance from particle i
/// to its `neighbours`-th nearest other particle, so that the circle (sphere) of radius 2h_i
/// holds exactly that many neighbours, the last on its edge (the "exact neighbour number"
/// reading of a code's N_neigh; the engine's h instead follows the density,
/// h = η (m/ρ)^(1/D), and holds N_neigh neighbours only on average). `guess` is any
/// positive first radius per particle (e.g. the engine's h); the search widens from 2 guess
/// by factors of 1.5 until enough particles are found. Ties are broken by distance only, so
/// the result does not depend on the thread count.
pub fn exact_count_smoothing_lengths<const D: usize>(
    position: &[Vector<D>],
    guess: &[f64],
    neighbours: usize,
) -> Vec<f64> {
    assert!(
        position.len() > neighbours,
        "fewer particles than neighbours"
    );
    let tree = Tree::build(position, guess);
    (0..position.len())
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(found, d2): &mut (Vec<u32>, Vec<f64>), i| {
                let xi = position[i];
                let mut radius = 2.0 * guess[i];
                loop {
                    found.clear();
                    tree.gather(&xi, radius, found);
                    // The particle itself is among the found.
                    if found.len() > neighbours {
                        break;
                    }
                    radius *= 1.5;
                }
                d2.clear();
                d2.extend(
                    found
                        .iter()
                        .filter(|&&j| j as usize != i)
                        .map(|&j| (position[j as usize] - xi).norm_squared()),
                );
                d2.select_nth_unstable_by(neighbours - 1, f64::total_cmp);
                0.5 * d2[neighbours - 1].sqrt()
            },
        )
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_count_h_on_a_square_lattice() {
        // Unit lattice: around an interior point the other points lie at distances 1 (4 of
        // them), √2 (4), 2 (4), √5 (8): the 8th neighbour is at √2, the 20th at √5.
        let position: Vec<Vector<2>> = (0..21)
            .flat_map(|i| (0..21).map(move |j| Vector::<2>::new(i as f64, j as f64)))
            .collect();
        let guess = vec![0.3; position.len()];
        let centre = 10 * 21 + 10;
        for (k, two_h) in [(8, 2f64.sqrt()), (20, 5f64.sqrt())] {
            let h = exact_count_smoothing_lengths(&position, &guess, k);
            assert!(
                (2.0 * h[centre] - two_h).abs() < 1e-12,
                "{k}: {}",
                h[centre]
            );
        }
        // A corner point has 2 neighbours at 1, 1 at √2, 2 at 2, 2 at √5: the 5th is at 2.
        let h = exact_count_smoothing_lengths(&position, &guess, 5);
        assert!((2.0 * h[0] - 2.0).abs() < 1e-12);
    }
}

//! Where the Courant step goes: each particle's step C_cour h/(c + β a) under Phantom's
//! signal speed (Price et al. 2018; the engine's `courant_signal = "phantom"`), with
//! a = max_j max(0, −v_ij·r̂_ij) the fastest approach over its neighbours, split into the
//! rate the sound speed asks for and the rate the approach asks for.
//!
//! In a linear velocity field v = A x the approach of a neighbour at offset r is
//! −r̂·A·r̂ |r|: zero in rigid rotation, k |r| in a uniform contraction v = −k x, and up to
//! |s| |r|/2 in a plane shear v_y = s x (at 45° to it). A Keplerian disc's shear across a
//! kernel of radius 2h, s = −(3/2)Ω, therefore gives a = (3/2) Ω h: a step independent of h.

use sph_core::Vector;

/// One particle's Courant budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourantRates {
    /// a = max_j max(0, −v_ij·r̂_ij) (velocity units).
    pub approach_speed: f64,
    /// c/(C_cour h): the steps per unit time the sound speed alone asks for.
    pub sound_rate: f64,
    /// β a/(C_cour h): the steps per unit time the approach adds.
    pub approach_rate: f64,
}

impl CourantRates {
    /// 1/dt = (c + β a)/(C_cour h).
    pub fn rate(&self) -> f64 {
        self.sound_rate + self.approach_rate
    }
}

/// The Courant budget of every particle, over the neighbour lists given (the engine's
/// symmetric lists, or any others). A neighbour at the particle's own position is skipped,
/// as the force loop skips it.
pub fn courant_rates<const D: usize>(
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    smoothing_length: &[f64],
    neighbours: &[Vec<u32>],
    sound_speed: &[f64],
    beta: f64,
    courant: f64,
) -> Vec<CourantRates> {
    neighbours
        .iter()
        .enumerate()
        .map(|(i, list)| {
            let approach_speed = list
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    let dx = position[i] - position[j];
                    let r = dx.norm();
                    if r == 0.0 {
                        0.0
                    } else {
                        (-(velocity[i] - velocity[j]).dot(&dx) / r).max(0.0)
                    }
                })
                .fold(0.0, f64::max);
            let step_length = courant * smoothing_length[i];
            CourantRates {
                approach_speed,
                sound_rate: sound_speed[i] / step_length,
                approach_rate: beta * approach_speed / step_length,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square lattice of spacing 1 with every other point within `reach` as neighbour.
    fn lattice(n: i32, reach: f64) -> (Vec<Vector<2>>, Vec<Vec<u32>>) {
        let x: Vec<Vector<2>> = (0..n)
            .flat_map(|i| (0..n).map(move |j| Vector::<2>::new(f64::from(i), f64::from(j))))
            .collect();
        let lists = x
            .iter()
            .map(|a| {
                (0..x.len() as u32)
                    .filter(|&j| {
                        let r = (x[j as usize] - a).norm();
                        r > 0.0 && r <= reach
                    })
                    .collect()
            })
            .collect();
        (x, lists)
    }

    fn rates_of(field: impl Fn(&Vector<2>) -> Vector<2>, reach: f64) -> Vec<CourantRates> {
        let (x, lists) = lattice(9, reach);
        let v: Vec<Vector<2>> = x.iter().map(field).collect();
        let n = x.len();
        courant_rates(&x, &v, &vec![1.0; n], &lists, &vec![0.5; n], 2.0, 0.3)
    }

    #[test]
    fn rigid_rotation_approaches_nowhere() {
        for r in rates_of(|x| Vector::<2>::new(-x[1], x[0]) * 0.7, 2.0) {
            assert!(r.approach_speed.abs() < 1e-14, "{r:?}");
            // Only the sound speed's rate: c/(C_cour h) = 0.5/0.3.
            assert!((r.rate() - 0.5 / 0.3).abs() < 1e-14);
        }
    }

    #[test]
    fn a_contraction_approaches_at_k_times_the_farthest_neighbour() {
        // v = −k x: every pair approaches at k r; the farthest neighbour within 2 on the
        // unit lattice of an interior point is at 2 (along an axis).
        let k = 0.25;
        let rates = rates_of(|x| -x * k, 2.0);
        let interior = 4 * 9 + 4;
        assert!((rates[interior].approach_speed - 2.0 * k).abs() < 1e-14);
        assert!((rates[interior].approach_rate - 2.0 * 2.0 * k / 0.3).abs() < 1e-13);
    }

    #[test]
    fn a_plane_shear_approaches_at_half_the_shear_times_the_diagonal() {
        // v_y = s x: −v_ij·r̂ = −s x y/r for an offset (x, y). Of the neighbours within 2
        // the diagonal ones, r = √2, give |s| √2/2; those along an axis give 0 and (2, 0)
        // is the farthest but does not approach.
        let s = -1.5;
        let rates = rates_of(|x| Vector::<2>::new(0.0, s * x[0]), 2.0);
        let interior = 4 * 9 + 4;
        let expected = s.abs() * 2f64.sqrt() / 2.0;
        assert!(
            (rates[interior].approach_speed - expected).abs() < 1e-14,
            "{:?} against {expected}",
            rates[interior]
        );
    }
}

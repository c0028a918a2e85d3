//! Which AV term does the work: the viscous dissipation rate Σ_i m_i du_i/dt of a set of
//! particles, summed separately over the linear (α c̄ μ) and the quadratic (β μ²) term of
//! Π_ij, from the engine's per-particle split ([`sph_core::forces::ViscousHeating`]).

use serde::{Deserialize, Serialize};
use sph_core::forces::ViscousHeating;

/// Dissipation rates (code units: M_sun au² per code time³) of a set of particles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DissipationSplit {
    /// Σ m_i du_i/dt from the linear term.
    pub linear: f64,
    /// From the quadratic term, as the run's switch scales it.
    pub quadratic: f64,
    /// From the quadratic term with β unswitched (what it would be without Eq. 2).
    pub quadratic_unswitched: f64,
}

impl DissipationSplit {
    /// The quadratic term's share of the dissipation (NaN where there is none).
    pub fn quadratic_share(&self) -> f64 {
        let total = self.linear + self.quadratic;
        if total > 0.0 {
            self.quadratic / total
        } else {
            f64::NAN
        }
    }

    /// The dissipation of the linear-only form (β unswitched) over the run's: 1 for a
    /// run without a switch or in the linear-only form (NaN where there is none).
    pub fn unswitched_over_switched(&self) -> f64 {
        let total = self.linear + self.quadratic;
        if total > 0.0 {
            (self.linear + self.quadratic_unswitched) / total
        } else {
            f64::NAN
        }
    }

    /// The sum of two splits (of two sets of particles, or two times).
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            linear: self.linear + other.linear,
            quadratic: self.quadratic + other.quadratic,
            quadratic_unswitched: self.quadratic_unswitched + other.quadratic_unswitched,
        }
    }
}

/// The split summed over the particles `i` for which `include(i)`, each weighted by its
/// mass `mass[i]`; `heating[i]` is particle i's du_i/dt by term.
pub fn dissipation_split(
    mass: &[f64],
    heating: &[ViscousHeating],
    include: impl Fn(usize) -> bool,
) -> DissipationSplit {
    let mut out = DissipationSplit::default();
    for (i, (m, h)) in mass.iter().zip(heating).enumerate() {
        if include(i) {
            out.linear += m * h.linear;
            out.quadratic += m * h.quadratic;
            out.quadratic_unswitched += m * h.quadratic_unswitched;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_weights_by_mass_and_counts_only_the_chosen_particles() {
        let heating = [
            ViscousHeating {
                linear: 1.0,
                quadratic: 3.0,
                quadratic_unswitched: 6.0,
            },
            ViscousHeating {
                linear: 10.0,
                quadratic: 0.0,
                quadratic_unswitched: 0.0,
            },
            ViscousHeating {
                linear: 100.0,
                quadratic: 100.0,
                quadratic_unswitched: 100.0,
            },
        ];
        let s = dissipation_split(&[2.0, 1.0, 5.0], &heating, |i| i < 2);
        assert_eq!(
            s,
            DissipationSplit {
                linear: 12.0,
                quadratic: 6.0,
                quadratic_unswitched: 12.0
            }
        );
        assert_eq!(s.quadratic_share(), 6.0 / 18.0);
        assert_eq!(s.unswitched_over_switched(), 24.0 / 18.0);
        let none = dissipation_split(&[1.0; 3], &heating, |_| false);
        assert!(none.quadratic_share().is_nan() && none.unswitched_over_switched().is_nan());
        assert_eq!(s.plus(&s).linear, 24.0);
    }
}

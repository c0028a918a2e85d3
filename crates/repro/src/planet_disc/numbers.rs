//! The numbers of a case at the end: Σ without the planet's gas, the gap (troughs, floor,
//! widths), the wakes' contrasts, the AV multiplier by region and its dissipation by term.

use super::{PlanetCaseResult, PlanetExperiment};
use diagnostics::dissipation::{DissipationSplit, dissipation_split};
use diagnostics::map::interpolate_on_circles;
use diagnostics::profile::Profile;
use serde::{Deserialize, Serialize};
use sph_core::{Particles, Simulation, Vector, units};

/// Azimuths at which each wake circle's Σ is sampled for its contrast.
pub const WAKE_SAMPLES: usize = 720;

/// The numbers of one case (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanetNumbers {
    /// Σ(R_p)/Σ₀(R_p), azimuthally averaged in the bin holding the planet's radius.
    pub gap_depth: f64,
    /// Radial extent (au) of the gap about R_p: the troughs with Σ/Σ₀ < 1/2 that begin
    /// within 2 R_H of the orbit on either side, and the co-orbital bins between them
    /// (0 if there is no trough; see `gap_width`).
    pub gap_width: f64,
    /// max_φ Σ / mean_φ Σ along each wake radius.
    pub wake_contrast: Vec<f64>,
    /// Mean AV multiplier away from the planet and in its wake (see [`numbers`]).
    pub multiplier_away: f64,
    pub multiplier_wake: f64,
    /// AV dissipation by term away from the planet and in its wake, at the end (the state
    /// refreshed: see [`dissipation_at_end`]); zero in a record written before it was
    /// measured.
    #[serde(default)]
    pub dissipation_away: DissipationSplit,
    #[serde(default)]
    pub dissipation_wake: DissipationSplit,
    /// The gap as planet-disc papers measure it ([`diagnostics::gap`]) on the same Σ/Σ₀:
    /// troughs searched within 5 R_H of the orbit; `None` in a record written before it
    /// was measured.
    #[serde(default)]
    pub gap: Option<diagnostics::gap::Gap>,
    /// Mean smoothing length (au) of the particles in the radial bin of the orbit, outside
    /// 2 R_H of the planet (the resolution at which the gap is resolved); 0 in a record
    /// written before it was measured.
    #[serde(default)]
    pub smoothing_length_at_orbit: f64,
    /// Σ (M_sun/au²) on `profile_end`'s bins without the gas within 2 R_H of the planet:
    /// over `profile_start` it is the Σ/Σ₀ the gap numbers are measured on; empty in a
    /// record written before it was kept.
    #[serde(default)]
    pub sigma_without_planet: Vec<f64>,
}

/// Where a particle at `x` is, for the numbers: away from the planet at `planet` (more than
/// 3 au from it and 2 au from its orbit of radius `a` in radius), in its wake (within 3 au,
/// outside `inner`, 2 R_H), or neither.
fn region(x: &Vector<2>, planet: &Vector<2>, a: f64, inner: f64) -> Option<Region> {
    let d = (x - planet).norm();
    if d > 3.0 && (x.norm() - a).abs() > 2.0 {
        Some(Region::Away)
    } else if d <= 3.0 && d > inner {
        Some(Region::Wake)
    } else {
        None
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Away,
    Wake,
}

/// The AV dissipation split by term ([`diagnostics::dissipation`]) away from the planet and
/// in its wake, on the state of `sim` recomputed in place ([`Simulation::refresh`]: the
/// neighbour lists a resumed run lacks, so that a case resumed at its end measures what the
/// uninterrupted one does). Call it after everything else is read off the final state.
pub fn dissipation_at_end(
    exp: &PlanetExperiment,
    sim: &mut Simulation<2>,
    planet: Vector<2>,
) -> anyhow::Result<(DissipationSplit, DissipationSplit)> {
    sim.refresh()?;
    let heating = sim.viscous_heating();
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let a = exp.planet.orbit_radius;
    let p = &sim.particles;
    let within = |wanted: Region| {
        dissipation_split(&p.mass, &heating, |i| {
            region(&p.position[i], &planet, a, 2.0 * hill) == Some(wanted)
        })
    };
    Ok((within(Region::Away), within(Region::Wake)))
}

/// Σ(R) on `edges` without the gas within `radius` of `centre`, each annulus's area
/// reduced by the part of that disc inside it (counted on a 200 × 200 grid over the disc):
/// the azimuthal average of the disc itself, without the gas bound to the planet, which
/// would read as a spike at the planet's radius where the gap is. Also returns the
/// particles counted in each bin.
fn sigma_without(
    edges: &[f64],
    position: &[Vector<2>],
    mass: &[f64],
    centre: &Vector<2>,
    radius: f64,
) -> (Vec<f64>, Vec<u64>) {
    let bins = edges.len() - 1;
    let bin_of = |r: f64| edges.windows(2).position(|w| w[0] <= r && r < w[1]);
    let mut m = vec![0.0; bins];
    let mut count = vec![0u64; bins];
    for (x, &mi) in position.iter().zip(mass) {
        if (x - centre).norm() > radius
            && let Some(k) = bin_of(x.norm())
        {
            m[k] += mi;
            count[k] += 1;
        }
    }
    let cells = 200;
    let side = 2.0 * radius / cells as f64;
    let mut cut = vec![0.0; bins];
    for a in 0..cells {
        for b in 0..cells {
            let offset = Vector::<2>::new(
                -radius + (a as f64 + 0.5) * side,
                -radius + (b as f64 + 0.5) * side,
            );
            if offset.norm() <= radius
                && let Some(k) = bin_of((centre + offset).norm())
            {
                cut[k] += side * side;
            }
        }
    }
    let sigma = (0..bins)
        .map(|k| {
            let area = std::f64::consts::PI * (edges[k + 1].powi(2) - edges[k].powi(2));
            m[k] / (area - cut[k]).max(1e-300)
        })
        .collect();
    (sigma, count)
}

/// Σ(R) of the disc's particles at `x` with masses `m`, in `[output] profile_bins` annuli
/// over [`PlanetExperiment::profile_range`].
pub fn disc_profile(exp: &PlanetExperiment, x: &[Vector<2>], m: &[f64]) -> Profile {
    let (r_min, r_max) = exp.profile_range();
    diagnostics::profile::surface_density(x, m, r_min, r_max, exp.output.profile_bins)
}

/// Gap, wakes and AV multiplier of a case. The gap is measured on Σ(R) without the gas
/// within 2 R_H of the planet (see `sigma_without`). "Away": particles more than 3 au from
/// the planet and more than 2 au from its orbit in radius; "wake": particles within 3 au
/// of the planet but outside 2 R_H.
/// `start` and `end` are Σ(R) at t = 0 and now, `p` the particles now and `planet` the
/// planet's position.
pub fn numbers(
    exp: &PlanetExperiment,
    start: &Profile,
    end: &Profile,
    p: &Particles<2>,
    planet: Vector<2>,
) -> PlanetNumbers {
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let a = exp.planet.orbit_radius;
    let (sigma_disc, counts) = sigma_without(&end.edges, &p.position, &p.mass, &planet, 2.0 * hill);
    let ratio: Vec<f64> = sigma_disc
        .iter()
        .zip(&start.sigma)
        .map(|(&s, &s0)| if s0 > 0.0 { s / s0 } else { f64::NAN })
        .collect();
    let k_p = end
        .edges
        .windows(2)
        .position(|w| w[0] <= a && a < w[1])
        .unwrap_or(0);
    let gap_depth = ratio[k_p];
    let gap = diagnostics::gap::measure(&end.edges, &ratio, &counts, a, 5.0 * hill, 2.0 * hill);
    let gap_width = gap.width_half_sigma0;
    let (lo, hi) = (end.edges[k_p], end.edges[k_p + 1]);
    let at_orbit: Vec<f64> = (0..p.len())
        .filter(|&i| {
            let r = p.position[i].norm();
            lo <= r && r < hi && (p.position[i] - planet).norm() > 2.0 * hill
        })
        .map(|i| p.smoothing_length[i])
        .collect();
    let smoothing_length_at_orbit = at_orbit.iter().sum::<f64>() / at_orbit.len().max(1) as f64;
    let (_, circles) = interpolate_on_circles(
        exp.numerics.kernel,
        &p.position,
        &p.mass,
        &p.smoothing_length,
        &exp.output.wake_radii,
        WAKE_SAMPLES,
    );
    let wake_contrast = circles
        .iter()
        .map(|s| {
            let mean = s.iter().sum::<f64>() / s.len() as f64;
            s.iter().copied().fold(0.0, f64::max) / mean
        })
        .collect();
    let (mut away, mut n_away, mut wake, mut n_wake) = (0.0, 0usize, 0.0, 0usize);
    for (x, &f) in p.position.iter().zip(&p.av_multiplier) {
        match region(x, &planet, a, 2.0 * hill) {
            Some(Region::Away) => {
                away += f;
                n_away += 1;
            }
            Some(Region::Wake) => {
                wake += f;
                n_wake += 1;
            }
            None => {}
        }
    }
    PlanetNumbers {
        gap_depth,
        gap_width,
        wake_contrast,
        multiplier_away: away / n_away.max(1) as f64,
        multiplier_wake: wake / n_wake.max(1) as f64,
        dissipation_away: DissipationSplit::default(),
        dissipation_wake: DissipationSplit::default(),
        gap: Some(gap),
        smoothing_length_at_orbit,
        sigma_without_planet: sigma_disc,
    }
}

/// The aspect ratio H/R = c/(Ω R) of the isothermal disc at the planet's orbit, Ω the
/// Keplerian angular velocity about the star.
pub fn aspect_ratio_at_orbit(exp: &PlanetExperiment) -> f64 {
    let c =
        units::isothermal_sound_speed(exp.physics.temperature, exp.physics.mean_molecular_weight);
    let a = exp.planet.orbit_radius;
    c / (exp.disc.star_mass / a).sqrt()
}

impl PlanetNumbers {
    /// A trough's minimum, radius and particles, NaN where there is none.
    pub fn trough(
        &self,
        side: impl Fn(&diagnostics::gap::Gap) -> Option<diagnostics::gap::Trough>,
    ) -> (f64, f64, f64) {
        self.gap
            .as_ref()
            .and_then(side)
            .map_or((f64::NAN, f64::NAN, f64::NAN), |t| {
                (t.minimum, t.radius, t.particles as f64)
            })
    }

    /// The gap floor ([`diagnostics::gap::Gap::depth`]), NaN where there is none.
    pub fn gap_floor(&self) -> f64 {
        self.gap.and_then(|g| g.depth()).unwrap_or(f64::NAN)
    }

    /// The gap's width at half depth, NaN where there is none.
    pub fn width_half_depth(&self) -> f64 {
        self.gap.map_or(f64::NAN, |g| g.width_half_depth)
    }
}

/// A trough's minimum, radius and particles, NaN where the record has none.
pub(super) fn trough_of(
    r: &PlanetCaseResult,
    side: impl Fn(&diagnostics::gap::Gap) -> Option<diagnostics::gap::Trough>,
) -> (f64, f64, f64) {
    r.numbers.trough(side)
}

/// The gap floor ([`diagnostics::gap::Gap::depth`]), NaN where the record has none.
pub fn gap_floor(r: &PlanetCaseResult) -> f64 {
    r.numbers.gap_floor()
}

/// The gap's width at half depth, NaN where the record has none.
pub fn width_half_depth(r: &PlanetCaseResult) -> f64 {
    r.numbers.width_half_depth()
}

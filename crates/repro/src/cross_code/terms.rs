//! The accelerations term by term: ours on the initial state against the other code's over
//! its first short step, particle by particle.
//!
//! For every case with a `step` dump, the SPH acceleration (pressure and AV; the star's
//! pull, −G M x/|x|³ in both codes, is taken off the other code's) is compared per particle,
//! |a_ours − a_theirs|/|a_theirs|; the AV alone is each code's case less its pressure-only
//! case (the case with α = β = 0 and a step dump).

use super::{CrossCase, CrossCodeExperiment, sph_accelerations, their_sph_accelerations};
use crate::readers::phantom_dump::{DumpParticles, PhantomDump};
use sph_core::Vector;
use std::path::Path;

/// One term of one case, ours against theirs over every particle.
#[derive(Debug, Clone)]
pub struct TermComparison {
    pub case: String,
    /// "pressure + AV" or "AV".
    pub term: &'static str,
    pub particles: usize,
    /// Median, 99th percentile and largest |a_ours − a_theirs|/|a_theirs|.
    pub median: f64,
    pub p99: f64,
    pub worst: f64,
    /// The other code's identity (`iorig`) of the particle with the largest difference.
    pub worst_iorig: i64,
    /// The rms of |a_theirs| over the particles (our units), the scale of the term.
    pub rms: f64,
    /// The largest |a_ours − a_theirs| over the particle's whole SPH acceleration (theirs):
    /// the scale of the error of a term taken as the difference of two whole accelerations
    /// (for "pressure + AV", `worst` itself).
    pub worst_of_total: f64,
    /// The term's torque on the gas inside the ring's mean radius, Σ m (x a_y − y a_x) over
    /// those particles (M_sun au²/code time²), ours and theirs: for the AV, the angular
    /// momentum it carries outwards across the ring's middle (the spreading's cause).
    /// (`None` for h.)
    pub torque_ours: Option<f64>,
    pub torque_theirs: Option<f64>,
    /// What the two codes' h solves allow: (D + 1) tolh with the other code's tolh, h being
    /// converged to tolh in each and the pair terms scaling as h^−(D+1).
    pub tolerance: f64,
}

/// One case on the initial state in both codes: each particle's SPH acceleration and h,
/// ours and theirs, and the other code's tolh.
struct BothCodes {
    ours: Vec<Vector<3>>,
    theirs: Vec<Vector<3>>,
    h_ours: Vec<f64>,
    h_theirs: Vec<f64>,
    tolh: f64,
}

/// The median, 99th percentile and largest of per-particle differences, and where the
/// largest is (its index).
struct Distribution {
    count: usize,
    median: f64,
    p99: f64,
    largest: f64,
    largest_at: usize,
}

impl Distribution {
    fn of(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<(f64, usize)> = values.enumerate().map(|(k, x)| (x, k)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let quantile = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize].0;
        let (largest, largest_at) = v[v.len() - 1];
        Self {
            count: v.len(),
            median: quantile(0.5),
            p99: quantile(0.99),
            largest,
            largest_at,
        }
    }
}

/// The smoothing lengths: ours solved on the initial state against the other code's after
/// its short step (h moves by O(Δt/t_dyn) over it), per particle.
fn compare_h(
    case: &str,
    ours: &[f64],
    theirs: &[f64],
    iorig: &[i64],
    tolerance: f64,
) -> TermComparison {
    let d = Distribution::of(ours.iter().zip(theirs).map(|(a, b)| (a - b).abs() / b));
    TermComparison {
        case: case.to_owned(),
        term: "h",
        particles: d.count,
        median: d.median,
        p99: d.p99,
        worst: d.largest,
        worst_iorig: iorig[d.largest_at],
        rms: (theirs.iter().map(|h| h * h).sum::<f64>() / theirs.len() as f64).sqrt(),
        worst_of_total: d.largest,
        torque_ours: None,
        torque_theirs: None,
        tolerance,
    }
}

/// Per-particle relative differences of `ours` against `theirs`, summarised.
fn compare(
    case: &str,
    term: &'static str,
    (ours, theirs): (&[Vector<3>], &[Vector<3>]),
    total: &[Vector<3>],
    initial: &DumpParticles,
    tolerance: f64,
) -> TermComparison {
    let iorig = &initial.iorig;
    let (mean_radius, _) = diagnostics::ring::radial_moments(&initial.position, &initial.mass);
    let torque = |a: &[Vector<3>]| -> f64 {
        initial
            .position
            .iter()
            .zip(&initial.mass)
            .zip(a)
            .filter(|((x, _), _)| x[0].hypot(x[1]) < mean_radius)
            .map(|((x, m), a)| m * (x[0] * a[1] - x[1] * a[0]))
            .sum()
    };
    let d = Distribution::of(
        ours.iter()
            .zip(theirs)
            .map(|(a, b)| (a - b).norm() / b.norm()),
    );
    let rms = (theirs.iter().map(|a| a.norm_squared()).sum::<f64>() / theirs.len() as f64).sqrt();
    let worst_of_total = ours
        .iter()
        .zip(theirs)
        .zip(total)
        .map(|((a, b), t)| (a - b).norm() / t.norm())
        .fold(0.0, f64::max);
    TermComparison {
        case: case.to_owned(),
        term,
        particles: d.count,
        median: d.median,
        p99: d.p99,
        worst: d.largest,
        worst_iorig: iorig[d.largest_at],
        rms,
        worst_of_total,
        torque_ours: Some(torque(ours)),
        torque_theirs: Some(torque(theirs)),
        tolerance,
    }
}

/// Every case's terms, in case order: h on the pressure-only case (the case with α = β = 0
/// and a step dump), then each case's whole SPH acceleration and, but for that case, its AV.
pub fn term_comparisons(
    exp: &CrossCodeExperiment,
    root: &Path,
    initial: &DumpParticles,
) -> anyhow::Result<Vec<TermComparison>> {
    let star_mass = exp.star.mass * initial.to_ours.1;
    let both = |case: &CrossCase| -> anyhow::Result<Option<BothCodes>> {
        let Some(step) = &case.step else {
            return Ok(None);
        };
        let dump = PhantomDump::read(&root.join(step))?;
        let tolh = dump.header_real("tolh")?;
        let after = dump.particles(true)?;
        let (ours, h_ours) = sph_accelerations(exp, initial, case)?;
        Ok(Some(BothCodes {
            theirs: their_sph_accelerations(initial, &after, star_mass)?,
            ours,
            h_ours,
            h_theirs: after.smoothing_length,
            tolh,
        }))
    };
    let is_pressure_only = |c: &CrossCase| c.alpha == 0.0 && c.beta == 0.0;
    let pressure_only = exp
        .cases
        .iter()
        .position(|c| is_pressure_only(c) && c.step.is_some());
    let baseline = match pressure_only {
        Some(k) => both(&exp.cases[k])?,
        None => None,
    };
    let mut out = Vec::new();
    if let (Some(k), Some(b)) = (pressure_only, &baseline) {
        // Both h converged, each to its own tolerance.
        out.push(compare_h(
            &exp.cases[k].label,
            &b.h_ours,
            &b.h_theirs,
            &initial.iorig,
            b.tolh + exp.numerics.h_tolerance,
        ));
    }
    for (k, case) in exp.cases.iter().enumerate() {
        let computed;
        let codes = if Some(k) == pressure_only {
            baseline.as_ref()
        } else {
            computed = both(case)?;
            computed.as_ref()
        };
        let Some(codes) = codes else {
            continue;
        };
        // The pair terms scale as h^−(D+1), each h converged to tolh.
        let tolerance = 4.0 * codes.tolh;
        out.push(compare(
            &case.label,
            "pressure + AV",
            (&codes.ours, &codes.theirs),
            &codes.theirs,
            initial,
            tolerance,
        ));
        if let Some(b) = &baseline
            && !is_pressure_only(case)
        {
            let minus = |a: &[Vector<3>], b: &[Vector<3>]| -> Vec<Vector<3>> {
                a.iter().zip(b).map(|(x, y)| x - y).collect()
            };
            out.push(compare(
                &case.label,
                "AV",
                (
                    &minus(&codes.ours, &b.ours),
                    &minus(&codes.theirs, &b.theirs),
                ),
                &codes.theirs,
                initial,
                tolerance,
            ));
        }
    }
    Ok(out)
}

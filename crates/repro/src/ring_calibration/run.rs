//! One case at one resolution: the ring's evolution, its samples of s²(t), and ν read off
//! them; and the slope dν/dα over cases that differ only in α.

use super::{CalibrationCase, CalibrationExperiment, Prediction};
use crate::config::RingSetup;
use crate::ic::gaussian_ring_3d;
use crate::runner;
use diagnostics::ring::{linear_fit, radial_moments};
use serde::{Deserialize, Serialize};
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, TimeStepping};

/// One sample of a run.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Sample {
    /// Code units.
    pub time: f64,
    pub radial_variance: f64,
    pub mean_smoothing_length: f64,
    pub accreted: usize,
}

/// The least-squares slope of y(t) and its formal standard error (from the residuals; the
/// samples of a ring's s² are correlated, so the true uncertainty is larger).
pub fn slope_with_error(t: &[f64], y: &[f64]) -> (f64, f64) {
    let (a, b) = linear_fit(t, y);
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let stt: f64 = t.iter().map(|ti| (ti - tm).powi(2)).sum();
    let rss: f64 = t
        .iter()
        .zip(y)
        .map(|(ti, yi)| (yi - a - b * ti).powi(2))
        .sum();
    let error = if n > 2.0 && stt > 0.0 {
        (rss / (n - 2.0) / stt).sqrt()
    } else {
        f64::NAN
    };
    (b, error)
}

/// One case at one resolution.
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    pub particles: usize,
    /// Which ring at this resolution (0-based).
    pub realisation: usize,
    pub case: CalibrationCase,
    pub samples: Vec<Sample>,
    /// ν from the fit window's slope of s²/6, and its formal error (code units).
    pub viscosity: f64,
    pub viscosity_error: f64,
    /// ⟨h⟩/H₀ over the fit window.
    pub h_over_h: f64,
    pub wall_seconds: f64,
    pub particle_updates: u64,
}

/// A run's α_SS and ratio, in both readings.
#[derive(Debug, Clone, Copy)]
pub struct Calibrated {
    pub alpha_ss: f64,
    pub alpha_ss_subtracted: f64,
    pub ratio: f64,
    pub ratio_subtracted: f64,
    pub predicted: Option<f64>,
}

impl CalibrationRun {
    /// α_SS = ν/(c₀H₀), raw and with the reference's ν₀ subtracted; ratio = α_SS/(α⟨h⟩/H₀).
    pub fn calibrated(&self, reference_viscosity: f64, c0: f64, h0: f64) -> Calibrated {
        let alpha_ss = self.viscosity / (c0 * h0);
        let alpha_ss_subtracted = (self.viscosity - reference_viscosity) / (c0 * h0);
        let per = self.case.alpha * self.h_over_h;
        let ratio = |a: f64| if per > 0.0 { a / per } else { f64::NAN };
        Calibrated {
            alpha_ss,
            alpha_ss_subtracted,
            ratio: ratio(alpha_ss),
            ratio_subtracted: ratio(alpha_ss_subtracted),
            predicted: self
                .case
                .prediction
                .ratio(self.case.alpha, self.case.beta, self.h_over_h),
        }
    }
}

pub(crate) fn run_case(
    exp: &CalibrationExperiment,
    particles: usize,
    realisation: usize,
    case: &CalibrationCase,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<CalibrationRun> {
    let (_, h0, period) = exp.reference();
    let sound_speed = exp.sound_speed();
    let ring = RingSetup {
        particles,
        ..exp.ring.clone()
    };
    let seed = crate::rng::realisation_seed(exp.experiment.seed, realisation);
    let (x, v, m) = gaussian_ring_3d(&ring, &sound_speed, seed);
    // First guess of h from the midplane density at the ring's peak (the solver does the rest).
    let rho_mid = ring.total_mass
        / ((2.0 * std::f64::consts::PI).powf(1.5) * ring.radius * ring.width)
        / ((2.0 * std::f64::consts::PI).sqrt() * h0);
    let n = &exp.numerics;
    let p = Particles::new(x, v, m.clone(), n.hfact * (m[0] / rho_mid).cbrt())?;
    let dt_sample = period / exp.run.samples_per_orbit as f64;
    let config = sph_core::SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(n.hfact, 3),
        pressure: true,
        sound_speed,
        alpha: case.alpha,
        beta: case.beta,
        courant: n.courant,
        acceleration_factor: n.acceleration_factor,
        orbit_fraction: n.orbit_fraction,
        dt_max: dt_sample,
        max_levels: n.max_levels,
        stepping: TimeStepping::Block,
        point_mass_forces: n.point_mass_forces,
        courant_signal: n.courant_signal,
        h_tolerance: n.h_tolerance,
        viscosity_terms: case.viscosity_terms,
        ..Default::default()
    };
    let star = PointMass::star(ring.star_mass).with_accretion_radius(n.accretion_radius);
    let start = std::time::Instant::now();
    let label = run_label(&case.label, particles, realisation);
    let mut sim = Simulation::new(p, vec![star], config, case.switch.build::<3>(case.alpha)?)
        .map_err(|e| anyhow::anyhow!("case `{label}`: {e}"))?;
    let sample = |sim: &Simulation<3>| {
        let p = &sim.particles;
        let (_, variance) = radial_moments(&p.position, &p.mass);
        let mass: f64 = p.mass.iter().sum();
        let h = p
            .mass
            .iter()
            .zip(&p.smoothing_length)
            .map(|(m, h)| m * h)
            .sum::<f64>()
            / mass;
        Sample {
            time: sim.time(),
            radial_variance: variance,
            mean_smoothing_length: h,
            accreted: sim.accreted().iter().map(|a| a.particles).sum(),
        }
    };
    let mut samples = vec![sample(&sim)];
    let total = exp.samples();
    for s in 1..=total {
        runner::stop_point(|| {
            format!(
                "case `{label}` stopped at sample {} of {total}; nothing was written (this kind has no checkpoints: rerun to start again)",
                s - 1
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{label}`: {e}"))?;
        samples.push(sample(&sim));
        bar.set_position(s as u64);
    }
    bar.finish();
    let from = exp.run.fit_from_orbits * period * (1.0 - 1e-9);
    let window: Vec<&Sample> = samples.iter().filter(|s| s.time >= from).collect();
    let t: Vec<f64> = window.iter().map(|s| s.time).collect();
    let s2: Vec<f64> = window.iter().map(|s| s.radial_variance / 6.0).collect();
    let (viscosity, viscosity_error) = slope_with_error(&t, &s2);
    let h_over_h =
        window.iter().map(|s| s.mean_smoothing_length).sum::<f64>() / window.len() as f64 / h0;
    Ok(CalibrationRun {
        particles,
        realisation,
        case: case.clone(),
        samples,
        viscosity,
        viscosity_error,
        h_over_h,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_updates: sim.stats().particle_updates,
    })
}

/// The third reading: the AV's viscosity per unit α from cases that differ only in α (the
/// same switch and β, at one resolution), dν/dα by least squares, as the ratio
/// (dν/dα)/(c₀ H₀ ⟨h⟩/H₀) with ⟨h⟩ the group's mean. Whatever of ν does not scale with α (the
/// spreading by pressure and particle noise, as far as AV does not damp it) drops out.
#[derive(Debug, Clone)]
pub struct AlphaSlope {
    pub particles: usize,
    pub realisation: usize,
    /// The α = 0 run's ν₀ on the same ring.
    pub reference: f64,
    /// The group's cases, in file order.
    pub labels: Vec<String>,
    pub alphas: Vec<f64>,
    pub beta: f64,
    pub h_over_h: f64,
    pub ratio: f64,
    /// ν at α → 0 of the fitted line, against the α = 0 run's ν₀.
    pub intercept: f64,
    pub predicted: Option<f64>,
}

/// Every group of two or more α that differ only in α, at each resolution.
pub fn alpha_slopes(exp: &CalibrationExperiment, runs: &[CalibrationRun]) -> Vec<AlphaSlope> {
    let (c0, h0, _) = exp.reference();
    let key = |r: &CalibrationRun| {
        (
            r.particles,
            r.realisation,
            format!("{:?} {:?}", r.case.switch, r.case.viscosity_terms),
            r.case.beta.to_bits(),
        )
    };
    let mut out: Vec<AlphaSlope> = Vec::new();
    let mut seen = Vec::new();
    for r in runs
        .iter()
        .filter(|r| r.case.prediction != Prediction::None)
    {
        if seen.contains(&key(r)) {
            continue;
        }
        seen.push(key(r));
        let group: Vec<&CalibrationRun> = runs
            .iter()
            .filter(|o| o.case.prediction != Prediction::None && key(o) == key(r))
            .collect();
        let alphas: Vec<f64> = group.iter().map(|g| g.case.alpha).collect();
        if alphas.iter().any(|&a| a != alphas[0]) {
            let nu: Vec<f64> = group.iter().map(|g| g.viscosity).collect();
            let (intercept, slope) = linear_fit(&alphas, &nu);
            let h_over_h = group.iter().map(|g| g.h_over_h).sum::<f64>() / group.len() as f64;
            out.push(AlphaSlope {
                particles: r.particles,
                realisation: r.realisation,
                reference: reference_viscosity(runs, r),
                labels: group.iter().map(|g| g.case.label.clone()).collect(),
                alphas,
                beta: r.case.beta,
                h_over_h,
                ratio: slope / (c0 * h0 * h_over_h),
                intercept,
                predicted: r.case.prediction.ratio(1.0, 0.0, h_over_h),
            });
        }
    }
    out
}

/// A run's name: the case, N and the ring (`#k` from the second on).
pub(crate) fn run_label(case: &str, particles: usize, realisation: usize) -> String {
    if realisation == 0 {
        format!("{case} at N = {particles}")
    } else {
        format!("{case} at N = {particles} #{}", realisation + 1)
    }
}

/// The reference's ν on the same ring.
pub(crate) fn reference_viscosity(runs: &[CalibrationRun], of: &CalibrationRun) -> f64 {
    runs.iter()
        .find(|r| {
            r.particles == of.particles
                && r.realisation == of.realisation
                && r.case.prediction == Prediction::None
        })
        .map_or(f64::NAN, |r| r.viscosity)
}

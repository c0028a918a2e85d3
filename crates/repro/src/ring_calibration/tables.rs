//! The tables of a run: the summary, s²(t) and dν/dα frames, and the markdown with the
//! ring-to-ring scatter.

use super::{AlphaSlope, Calibrated, CalibrationExperiment, CalibrationRun, Prediction};
use super::{alpha_slopes, reference_viscosity};
use crate::config::Scale;
use polars::prelude::*;

/// One row per case and resolution.
pub fn summary_frame(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> PolarsResult<DataFrame> {
    let (c0, h0, _) = exp.reference();
    let cal: Vec<Calibrated> = runs
        .iter()
        .map(|r| r.calibrated(reference_viscosity(runs, r), c0, h0))
        .collect();
    let f = |name: &str, g: &dyn Fn(usize) -> f64| {
        Column::new(name.into(), (0..runs.len()).map(g).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            runs.iter()
                .map(|r| r.case.label.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            runs.iter().map(|r| r.particles as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            runs.iter()
                .map(|r| r.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        f("alpha", &|k| runs[k].case.alpha),
        f("beta", &|k| runs[k].case.beta),
        f("nu", &|k| runs[k].viscosity),
        f("nu_formal_error", &|k| runs[k].viscosity_error),
        f("mean_h_over_H", &|k| runs[k].h_over_h),
        f("alpha_ss", &|k| cal[k].alpha_ss),
        f("alpha_ss_minus_reference", &|k| cal[k].alpha_ss_subtracted),
        f("ratio", &|k| cal[k].ratio),
        f("ratio_minus_reference", &|k| cal[k].ratio_subtracted),
        f("predicted_ratio", &|k| cal[k].predicted.unwrap_or(f64::NAN)),
        f("accreted", &|k| {
            runs[k].samples.last().map_or(0, |s| s.accreted) as f64
        }),
        f("wall_seconds", &|k| runs[k].wall_seconds),
        f("particle_updates", &|k| runs[k].particle_updates as f64),
    ])
}

/// s²(t) of every run, long format.
pub fn series_frame(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> PolarsResult<DataFrame> {
    let (_, h0, period) = exp.reference();
    let rows = runs
        .iter()
        .flat_map(|r| r.samples.iter().map(move |s| (r, s)));
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            rows.clone()
                .map(|(r, _)| r.case.label.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            rows.clone()
                .map(|(r, _)| r.particles as u64)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            rows.clone()
                .map(|(r, _)| r.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "orbits".into(),
            rows.clone()
                .map(|(_, s)| s.time / period)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "radial_variance_au2".into(),
            rows.clone()
                .map(|(_, s)| s.radial_variance)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "mean_h_over_H".into(),
            rows.clone()
                .map(|(_, s)| s.mean_smoothing_length / h0)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "accreted".into(),
            rows.map(|(_, s)| s.accreted as u64).collect::<Vec<_>>(),
        ),
    ])
}

/// One row per group of [`alpha_slopes`].
pub fn slopes_frame(slopes: &[AlphaSlope]) -> PolarsResult<DataFrame> {
    let f = |name: &str, g: &dyn Fn(&AlphaSlope) -> f64| {
        Column::new(name.into(), slopes.iter().map(g).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "cases".into(),
            slopes
                .iter()
                .map(|g| g.labels.join("; "))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            slopes
                .iter()
                .map(|g| g.particles as u64)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            slopes
                .iter()
                .map(|g| g.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        f("beta", &|g| g.beta),
        f("mean_h_over_H", &|g| g.h_over_h),
        f("ratio_from_slope", &|g| g.ratio),
        f("nu_at_zero_alpha", &|g| g.intercept),
        f("nu_reference", &|g| g.reference),
        f("predicted_ratio", &|g| g.predicted.unwrap_or(f64::NAN)),
    ])
}

/// The markdown summary.
pub fn markdown(exp: &CalibrationExperiment, runs: &[CalibrationRun], scale: Scale) -> String {
    let (c0, h0, period) = exp.reference();
    let sig = |x: f64| crate::report::significant_plain(x, 3);
    let r = &exp.ring;
    let mut s = format!(
        "# {}\n\n{}\n\nScale `{}`. Ring: R₀ = {} au, Gaussian width w = {} au (within ±{}w), {} M_sun about {} M_sun; \
         H/R = {} at R₀ (H₀ = {} au, w/H₀ = {}), c ∝ R^(−{}); hfact {} ({} neighbours); {} orbits at R₀ \
         ({} yr), s² sampled {} times an orbit, fitted from {} orbits on.\n\n\
         ν: the slope of s²(t)/6 over the fit window (± its formal error, from the residuals: the samples are \
         correlated, so it understates the uncertainty). α_SS = ν/(c₀H₀); \"− ref\": with the α = 0 run's ν₀ at the \
         same N subtracted. Ratio: α_SS/(α ⟨h⟩/H₀), ⟨h⟩ the mass-weighted mean h over the fit window.\n\n\
         | N | case | α | β | ⟨h⟩/H₀ | ν (au² per code time) | α_SS | α_SS − ref | ratio | ratio − ref | predicted | source | accreted | wall (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        exp.experiment.name,
        exp.experiment.description,
        scale.name(),
        r.radius,
        r.width,
        r.truncation,
        r.total_mass,
        r.star_mass,
        exp.gas.aspect_ratio,
        sig(h0),
        sig(r.width / h0),
        exp.gas.sound_speed_power,
        exp.numerics.hfact,
        sig(sph_core::kernel::neighbours_for_eta(exp.numerics.hfact, 3)),
        exp.run.orbits,
        sig(exp.run.orbits * period / (sph_core::units::YEAR_S / sph_core::units::time_unit_s())),
        exp.run.samples_per_orbit,
        exp.run.fit_from_orbits,
    );
    for run in runs {
        let c = run.calibrated(reference_viscosity(runs, run), c0, h0);
        let reference = run.case.prediction == Prediction::None;
        let blank = |x: f64| if reference { "—".to_owned() } else { sig(x) };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} ± {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            ring_name(run.particles, run.realisation),
            run.case.label,
            run.case.alpha,
            run.case.beta,
            sig(run.h_over_h),
            sig(run.viscosity),
            sig(run.viscosity_error),
            sig(c.alpha_ss),
            blank(c.alpha_ss_subtracted),
            blank(c.ratio),
            blank(c.ratio_subtracted),
            c.predicted.map_or("—".to_owned(), sig),
            run.case.prediction.source(),
            run.samples.last().map_or(0, |s| s.accreted),
            run.wall_seconds,
        ));
    }
    let slopes = alpha_slopes(exp, runs);
    if !slopes.is_empty() {
        s.push_str(
            "\nLinear in α: the slope dν/dα of the cases that differ only in α, as the ratio \
             (dν/dα)/(c₀H₀⟨h⟩/H₀); ν(α → 0) is the fitted line's intercept, beside the α = 0 run's ν₀ \
             (the part of the spreading that AV does not scale).\n\n\
             | N | cases | α | β | ⟨h⟩/H₀ | ratio from dν/dα | predicted (the α term) | ν(α → 0) | ν₀ (α = 0 run) |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
        for g in &slopes {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                ring_name(g.particles, g.realisation),
                g.labels.join("; "),
                g.alphas
                    .iter()
                    .map(|a| a.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                g.beta,
                sig(g.h_over_h),
                sig(g.ratio),
                g.predicted.map_or("—".to_owned(), sig),
                sig(g.intercept),
                sig(g.reference),
            ));
        }
    }
    s.push_str(&scatter_markdown(exp, runs, &slopes));
    s
}

/// "N" for the first ring at a resolution, "N #k" for the k-th.
fn ring_name(particles: usize, realisation: usize) -> String {
    if realisation == 0 {
        particles.to_string()
    } else {
        format!("{particles} #{}", realisation + 1)
    }
}

/// Mean and sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// Where a resolution has several rings: each ratio's mean ± standard deviation over them.
fn scatter_markdown(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
    slopes: &[AlphaSlope],
) -> String {
    let (c0, h0, _) = exp.reference();
    let sig = |x: f64| crate::report::significant_plain(x, 3);
    let mut s = String::new();
    for (k, &n) in exp.run.resolutions.iter().enumerate() {
        let rings = exp.run.realisations_at(k);
        if rings < 2 {
            continue;
        }
        if s.is_empty() {
            s.push_str(
                "\nOver the rings of a resolution: mean ± standard deviation of each ratio \
                 (the standard deviation is the ring-to-ring scatter; the mean's uncertainty is it over √n).\n\n\
                 | N | rings | case | ⟨h⟩/H₀ | ratio | ratio − ref | ratio from dν/dα |\n\
                 |---|---|---|---|---|---|---|\n",
            );
        }
        for case in exp
            .cases
            .iter()
            .filter(|c| c.prediction != Prediction::None)
        {
            let mine: Vec<&CalibrationRun> = runs
                .iter()
                .filter(|r| r.particles == n && r.case.label == case.label)
                .collect();
            let cal: Vec<Calibrated> = mine
                .iter()
                .map(|r| r.calibrated(reference_viscosity(runs, r), c0, h0))
                .collect();
            let (h, _) = mean_sd(&mine.iter().map(|r| r.h_over_h).collect::<Vec<_>>());
            let pm = |x: Vec<f64>| {
                if x.is_empty() {
                    "—".to_owned()
                } else {
                    let (m, sd) = mean_sd(&x);
                    format!("{} ± {}", sig(m), sig(sd))
                }
            };
            let from_slope: Vec<f64> = slopes
                .iter()
                .filter(|g| g.particles == n && g.labels.first() == Some(&case.label))
                .map(|g| g.ratio)
                .collect();
            s.push_str(&format!(
                "| {n} | {} | {} | {} | {} | {} | {} |\n",
                mine.len(),
                case.label,
                sig(h),
                pm(cal.iter().map(|c| c.ratio).collect()),
                pm(cal.iter().map(|c| c.ratio_subtracted).collect()),
                pm(from_slope),
            ));
        }
    }
    s
}

//! Table 2's outputs: the frame of a ring run (one row per case and realisation), the
//! time series in long form (with the alignments δA± where the file measures them), and the
//! markdown table with the paper's δΣ beside ours.

use super::RingCaseResult;
use crate::ensemble::Realised;
use crate::paper;
use crate::report::{identity_columns, significant_plain};
use polars::prelude::*;

/// The frame of a ring experiment, one row per case.
pub fn ring_frame(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let col_f = |name: &str, f: &dyn Fn(&RingCaseResult) -> f64| -> Column {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<f64>>())
    };
    let col_u = |name: &str, f: &dyn Fn(&RingCaseResult) -> u64| -> Column {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<u64>>())
    };
    let paper: Vec<Option<f64>> = results
        .iter()
        .map(|r| {
            if r.ours {
                None
            } else {
                paper::table2_delta_sigma(r.alpha, &r.switch)
            }
        })
        .collect();
    let mut columns = ring_identity_columns(results);
    columns.extend([
        col_f("alpha", &|r| r.alpha),
        Column::new(
            "switch".into(),
            results.iter().map(|r| r.switch.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "av_only_where_converging".into(),
            results
                .iter()
                .map(|r| r.av_only_where_converging)
                .collect::<Vec<_>>(),
        ),
        col_f("delta_sigma_pct", &|r| r.delta_sigma),
        col_f("delta_sigma_trend_pct", &|r| r.delta_sigma_trend),
        col_f("variance_growth_pct", &|r| r.variance_growth),
        col_f("nu_eff_au2_per_yr", &|r| r.effective_viscosity),
        col_f("viscosity_constant_k", &|r| r.viscosity_constant),
        col_f("alpha_ss", &|r| r.alpha_ss),
        col_f("mean_smoothing_length_au", &|r| {
            mean(&r.mean_smoothing_length)
        }),
        col_f("mean_av_multiplier", &|r| mean(&r.mean_multiplier)),
        col_f("av_dissipated", &|r| r.stats.av_dissipated),
        col_f("wall_time_s", &|r| r.wall_seconds),
        col_u("steps", &|r| r.stats.substeps),
        col_u("particle_updates", &|r| r.stats.particle_updates),
        Column::new("paper_delta_sigma_pct".into(), paper),
    ]);
    DataFrame::new_infer_height(columns)
}

/// [`identity_columns`] of ring results.
pub fn ring_identity_columns(results: &[RingCaseResult]) -> Vec<Column> {
    let rows: Vec<(&str, &str, usize, u64)> = results
        .iter()
        .map(|r| (r.label.as_str(), r.case_label(), r.realisation, r.seed))
        .collect();
    identity_columns(&rows)
}

/// The mean of a series (NaN when empty).
fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The time series of every case in long form: case (the run's label), the file's case, the
/// realisation (1-based), t (yr), Σ_max/Σ_max(0), growth of the radial variance (%), mean AV
/// multiplier, mass-weighted mean h (au).
pub fn ring_time_series(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let (mut case, mut t, mut sigma, mut var, mut f) = (vec![], vec![], vec![], vec![], vec![]);
    let (mut file_case, mut realisation, mut h) = (vec![], vec![], vec![]);
    for r in results {
        let (s0, v0) = (r.sigma_max[0], r.radial_variance[0]);
        for k in 0..r.times_years.len() {
            case.push(r.label.clone());
            file_case.push(r.case_label().to_owned());
            realisation.push(r.realisation as u64 + 1);
            t.push(r.times_years[k]);
            sigma.push(r.sigma_max[k] / s0);
            var.push(100.0 * (r.radial_variance[k] - v0) / v0);
            f.push(r.mean_multiplier[k]);
            h.push(r.mean_smoothing_length.get(k).copied().unwrap_or(f64::NAN));
        }
    }
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("file_case".into(), file_case),
        Column::new("realisation".into(), realisation),
        Column::new("t_yr".into(), t),
        Column::new("sigma_max_ratio".into(), sigma),
        Column::new("variance_growth_pct".into(), var),
        Column::new("mean_av_multiplier".into(), f),
        Column::new("mean_smoothing_length_au".into(), h),
    ])
}

fn fmt(x: f64, digits: usize) -> String {
    format!("{x:.digits$}")
}

/// The markdown table of Table 2: the paper's δΣ beside ours, one row per case (with several
/// realisations: mean ± standard error and the range), the effective viscosity ν_eff, the
/// constant K of ν = α c h / K and the Shakura-Sunyaev α it amounts to; then the paper's
/// orderings judged against the scatter.
pub fn table2_markdown(
    results: &[RingCaseResult],
    scale: crate::Scale,
    particles: usize,
    years: f64,
) -> String {
    let groups = crate::ensemble::by_case(results);
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    let mut s = String::new();
    s.push_str(&format!(
        "# Table 2: ring spreading, δΣ(%) ({} particles, {} yr, scale `{}`, {} realisation{})\n\n",
        particles,
        years,
        scale.name(),
        n,
        if n == 1 { "" } else { "s" }
    ));
    s.push_str("| α | switch | AV only where ∇·v<0 | δΣ paper | δΣ ours | δΣ range | ours − paper | δΣ trend | Δs²/s² (%) | ν_eff (au²/yr) | K | α_SS | mean f | steps | wall (s) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let f2 = |v: f64| fmt(v, 2);
    let e3 = |v: f64| format!("{v:.3e}");
    let g3 = |v: f64| significant_plain(v, 3);
    for g in &groups {
        let r = g[0];
        let of = |m: fn(&RingCaseResult) -> f64| crate::ensemble::values(g, m);
        let delta = of(|r| r.delta_sigma);
        let paper = if r.ours {
            None
        } else {
            paper::table2_delta_sigma(r.alpha, &r.switch)
        };
        let (p, d) = match paper {
            Some(v) => (fmt(v, 2), format!("{:+.2}", mean(&delta) - v)),
            None => ("— (ours)".to_owned(), "—".to_owned()),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.0} |\n",
            fmt(r.alpha, 1),
            r.switch,
            if r.av_only_where_converging {
                "yes"
            } else {
                "no"
            },
            p,
            crate::ensemble::cell(&delta, f2),
            crate::ensemble::range(&delta, f2),
            d,
            crate::ensemble::cell(&of(|r| r.delta_sigma_trend), f2),
            crate::ensemble::cell(&of(|r| r.variance_growth), f2),
            crate::ensemble::cell_to_error_scientific(&of(|r| r.effective_viscosity), e3),
            crate::ensemble::cell_to_error(&of(|r| r.viscosity_constant), g3),
            crate::ensemble::cell_to_error_scientific(&of(|r| r.alpha_ss), e3),
            fmt(mean(&of(|r| mean(&r.mean_multiplier))), 3),
            mean(&of(|r| r.stats.substeps as f64)),
            mean(&of(|r| r.wall_seconds)),
        ));
    }
    s.push_str("\nδΣ = 100 (Σ_max(0) − Σ_max(t_end))/Σ_max(0) over 100 radial bins (the paper's measure); ");
    s.push_str("δΣ trend from a least-squares line through Σ_max(t); Δs²/s² the growth of the mass-weighted radial ");
    s.push_str("variance (no bins); ν_eff = Δs²/(6t); K = α c h̄/ν_eff with the isothermal c and the run-averaged, ");
    s.push_str("mass-weighted mean h̄ (Murray 1996: K = 8 in 2D for AV on every pair, β = 0); α_SS = ν_eff Ω/c² at the ");
    s.push_str("ring's radius; mean f the run-averaged mean AV multiplier. ");
    if n > 1 {
        s.push_str("With several realisations: mean ± standard error; the range is the smallest and largest; steps and wall are means per realisation.");
    }
    s.push('\n');
    s.push_str(&crate::ensemble::orderings_markdown(
        results,
        paper::TABLE2_ORDERINGS,
        &[
            ("δΣ (%)", &|r: &RingCaseResult| r.delta_sigma),
            ("ν_eff (au²/yr)", &|r: &RingCaseResult| {
                r.effective_viscosity
            }),
        ],
        |v| significant_plain(v, 2),
    ));
    s
}

/// δA± of every case at every measurement, both readings, in long form, with the engine's h
/// and with h from the exact neighbour count (NaN where a run read back lacks the latter).
pub fn alignment_time_series(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let mut cols: [Vec<f64>; 9] = Default::default();
    let (mut case, mut file_case, mut realisation) = (Vec::new(), Vec::new(), Vec::new());
    for r in results {
        for (k, (t, a)) in r
            .alignment_times_years
            .iter()
            .zip(&r.alignments)
            .enumerate()
        {
            case.push(r.label.clone());
            file_case.push(r.case_label().to_owned());
            realisation.push(r.realisation as u64 + 1);
            cols[0].push(*t);
            cols[1].push(a[0].prograde_percent);
            cols[2].push(a[0].retrograde_percent);
            cols[3].push(a[1].prograde_percent);
            cols[4].push(a[1].retrograde_percent);
            let exact = r.alignments_exact_count_h.get(k);
            let nan =
                |f: fn(&[diagnostics::alignment::Alignments; 2]) -> f64| exact.map_or(f64::NAN, f);
            cols[5].push(nan(|e| e[0].prograde_percent));
            cols[6].push(nan(|e| e[0].retrograde_percent));
            cols[7].push(nan(|e| e[1].prograde_percent));
            cols[8].push(nan(|e| e[1].retrograde_percent));
        }
    }
    let [t, p, m, p1, m1, xp, xm, xp1, xm1] = cols;
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("file_case".into(), file_case),
        Column::new("realisation".into(), realisation),
        Column::new("t_yr".into(), t),
        Column::new("prograde_pct".into(), p),
        Column::new("retrograde_pct".into(), m),
        Column::new("prograde_pct_neighbours_only".into(), p1),
        Column::new("retrograde_pct_neighbours_only".into(), m1),
        Column::new("prograde_pct_exact_count_h".into(), xp),
        Column::new("retrograde_pct_exact_count_h".into(), xm),
        Column::new("prograde_pct_neighbours_only_exact_count_h".into(), xp1),
        Column::new("retrograde_pct_neighbours_only_exact_count_h".into(), xm1),
    ])
}

//! The frames and the markdown of a run.

use super::{
    CrossCodeExperiment, CrossResult, RingState, TermComparison, growth, largest_sigma_difference,
};
use crate::config::Scale;
use polars::prelude::*;
use sph_core::forces::ViscosityTerms;

/// One row per case and code.
pub fn summary_frame(start: &RingState, results: &[CrossResult]) -> PolarsResult<DataFrame> {
    let mut rows: Vec<(String, String, &RingState)> =
        vec![("initial".into(), "both".into(), start)];
    for r in results {
        rows.push((r.label.clone(), "sph-av".into(), &r.ours));
        if r.compare_label != "—" {
            rows.push((r.compare_label.clone(), "Phantom".into(), &r.theirs));
        }
    }
    let col = |name: &str, f: &dyn Fn(&RingState) -> f64| {
        Column::new(
            name.into(),
            rows.iter().map(|r| f(r.2)).collect::<Vec<f64>>(),
        )
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            rows.iter().map(|r| r.0.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "code".into(),
            rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>(),
        ),
        col("time", &|s| s.time),
        col("particles", &|s| s.particles as f64),
        col("accreted", &|s| s.accreted as f64),
        col("mean_radius_au", &|s| s.mean_radius),
        col("radial_variance_au2", &|s| s.radial_variance),
        col("radial_variance_growth_au2", &|s| growth(s, start)),
        col("nu_effective", &|s| {
            if s.time > start.time {
                growth(s, start) / (6.0 * (s.time - start.time))
            } else {
                0.0
            }
        }),
        col("sigma_max", &|s| s.sigma_max),
        col("prograde_percent", &|s| s.prograde_percent),
        col("retrograde_percent", &|s| s.retrograde_percent),
    ])
}

/// Σ(R) of every state, long format.
pub fn profile_frame(
    edges: &[f64],
    start: &RingState,
    results: &[CrossResult],
) -> PolarsResult<DataFrame> {
    let (mut case, mut code, mut inner, mut outer, mut sigma) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut push = |label: &str, who: &str, s: &RingState| {
        for (k, v) in s.sigma.iter().enumerate() {
            case.push(label.to_owned());
            code.push(who.to_owned());
            inner.push(edges[k]);
            outer.push(edges[k + 1]);
            sigma.push(*v);
        }
    };
    push("initial", "both", start);
    for r in results {
        push(&r.label, "sph-av", &r.ours);
        if let Some(h) = &r.ours_halved {
            push(&r.label, "sph-av, steps halved", h);
        }
        if r.compare_label != "—" {
            push(&r.compare_label, "Phantom", &r.theirs);
            if let Some(h) = &r.theirs_halved {
                push(&r.compare_label, "Phantom, steps halved", h);
            }
        }
    }
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("code".into(), code),
        Column::new("r_inner".into(), inner),
        Column::new("r_outer".into(), outer),
        Column::new("sigma".into(), sigma),
    ])
}

pub(crate) fn markdown(
    exp: &CrossCodeExperiment,
    start: &RingState,
    results: &[CrossResult],
    scale: Scale,
) -> String {
    let sig = |x: f64| crate::report::significant_plain(x, 4);
    let mut s = format!(
        "# {}\n\n{}\n\nInitial state: `{}` ({} particles, t = {} in our code units), scale: {}{}.\n\n\
         s²: the mass-weighted variance of the cylindrical radius (au²); Δs²: its growth since the start; \
         ν_eff = Δs²/(6 t) (a narrow ring spreads as a diffusion with 3ν). δA± with the particle in its group, \
         neighbours within 0.5 h in 3D, offsets projected on z = 0. Accreted: inside the star's accretion radius \
         ({} au); Phantom's are its particles with h ≤ 0.\n\n\
         | case | code | t | accreted | mean R (au) | s² (au²) | Δs² (au²) | ν_eff | Σ_max | δA+ (%) | δA− (%) | wall (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        exp.experiment.name,
        exp.experiment.description,
        exp.initial.phantom_dump.display(),
        start.particles,
        sig(start.time),
        scale.name(),
        if exp.end_fraction < 1.0 {
            format!(
                "; ours end at {} of the compared dumps' time",
                exp.end_fraction
            )
        } else {
            String::new()
        },
        exp.star.accretion_radius,
    );
    let row = |s: &mut String, label: &str, code: &str, st: &RingState, wall: &str| {
        let nu = if st.time > start.time {
            growth(st, start) / (6.0 * (st.time - start.time))
        } else {
            0.0
        };
        s.push_str(&format!(
            "| {label} | {code} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {wall} |\n",
            sig(st.time),
            st.accreted,
            sig(st.mean_radius),
            sig(st.radial_variance),
            sig(growth(st, start)),
            sig(nu),
            sig(st.sigma_max),
            st.prograde_percent,
            st.retrograde_percent,
        ));
    };
    row(&mut s, "initial", "both", start, "");
    for r in results {
        row(
            &mut s,
            &r.label,
            "sph-av",
            &r.ours,
            &format!("{:.0}", r.wall_seconds),
        );
        if r.compare_label != "—" {
            row(&mut s, &r.compare_label, "Phantom", &r.theirs, "");
        }
    }
    s
}

/// The name of a reading in the tables ("no AV" for a case without).
pub fn terms_name(r: &CrossResult) -> &'static str {
    match (r.viscous, r.viscosity_terms) {
        (false, _) => "no AV",
        (true, ViscosityTerms::MonaghanGingold) => "Monaghan-Gingold Π_ij",
        (true, ViscosityTerms::SignalSpeed) => "Phantom's signal-speed halves",
    }
}

/// One row per case and term of the accelerations on the initial state.
pub fn terms_frame(terms: &[TermComparison]) -> PolarsResult<DataFrame> {
    let col = |name: &str, f: &dyn Fn(&TermComparison) -> f64| {
        Column::new(name.into(), terms.iter().map(f).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            terms.iter().map(|t| t.case.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "term".into(),
            terms.iter().map(|t| t.term.to_owned()).collect::<Vec<_>>(),
        ),
        col("particles", &|t| t.particles as f64),
        col("median_relative_difference", &|t| t.median),
        col("p99_relative_difference", &|t| t.p99),
        col("largest_relative_difference", &|t| t.worst),
        col("largest_at_iorig", &|t| t.worst_iorig as f64),
        col("largest_difference_of_total", &|t| t.worst_of_total),
        Column::new(
            "torque_inside_mean_radius_ours".into(),
            terms.iter().map(|t| t.torque_ours).collect::<Vec<_>>(),
        ),
        Column::new(
            "torque_inside_mean_radius_theirs".into(),
            terms.iter().map(|t| t.torque_theirs).collect::<Vec<_>>(),
        ),
        col("rms_acceleration_theirs", &|t| t.rms),
        col("tolerance", &|t| t.tolerance),
    ])
}

/// One row per case set beside the other code's run: the spreading, Σ(R), the step error
/// and the accreted particles of both.
pub fn comparison_frame(start: &RingState, results: &[CrossResult]) -> PolarsResult<DataFrame> {
    let rows: Vec<&CrossResult> = results.iter().filter(|r| r.compare_label != "—").collect();
    let col = |name: &str, f: &dyn Fn(&CrossResult) -> Option<f64>| {
        Column::new(
            name.into(),
            rows.iter().map(|r| f(r)).collect::<Vec<Option<f64>>>(),
        )
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            rows.iter().map(|r| r.label.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "viscosity_terms".into(),
            rows.iter()
                .map(|r| terms_name(r).to_owned())
                .collect::<Vec<_>>(),
        ),
        col("growth_ours_au2", &|r| Some(growth(&r.ours, start))),
        col("growth_theirs_au2", &|r| Some(growth(&r.theirs, start))),
        col("growth_difference_percent", &|r| {
            Some(100.0 * (growth(&r.ours, start) / growth(&r.theirs, start) - 1.0))
        }),
        col("largest_sigma_difference_of_peak", &|r| {
            Some(largest_sigma_difference(&r.ours, &r.theirs))
        }),
        col("step_error_ours_au2", &|r| {
            r.ours_halved
                .as_ref()
                .map(|h| growth(h, start) - growth(&r.ours, start))
        }),
        col("step_error_theirs_au2", &|r| {
            r.theirs_halved
                .as_ref()
                .map(|h| growth(h, start) - growth(&r.theirs, start))
        }),
        col("sigma_step_error_ours_of_peak", &|r| {
            r.ours_halved
                .as_ref()
                .map(|h| largest_sigma_difference(h, &r.ours))
        }),
        col("sigma_step_error_theirs_of_peak", &|r| {
            r.theirs_halved
                .as_ref()
                .map(|h| largest_sigma_difference(h, &r.theirs))
        }),
        col("accreted_ours", &|r| Some(r.accreted_ours.len() as f64)),
        col("accreted_theirs", &|r| Some(r.accreted_theirs.len() as f64)),
        col("accreted_by_both", &|r| Some(common(r) as f64)),
    ])
}

/// How many particles both stars took.
fn common(r: &CrossResult) -> usize {
    r.accreted_ours
        .iter()
        .filter(|k| r.accreted_theirs.binary_search(k).is_ok())
        .count()
}

/// The markdown of the term-by-term table.
pub(crate) fn terms_markdown(terms: &[TermComparison]) -> String {
    let e = |x: f64| format!("{x:.1e}");
    let mut s = String::from(
        "## The accelerations on the initial state, particle by particle\n\n\
         Ours on the initial state against the other code's over its first short step \
         ((v₁ − v₀)/Δt less the star's mean pull; the star's −G M x/|x|³ is the same in both). \
         Relative difference |a_ours − a_theirs|/|a_theirs| over every particle; \"AV\" is each code's case less its \
         pressure-only case. Tolerance: (D + 1) tolh, both codes' h being converged to tolh; for h itself (ours solved \
         on the initial state, theirs after the step), the sum of the two codes' tolerances; rms: of \\|a\\| or of h.\n\n\
         The last column is the largest |a_ours − a_theirs| over the particle's whole SPH acceleration (theirs): the \
         AV, a difference of two whole accelerations, carries their errors, and nearly vanishes on a few particles, \
         where its own relative difference is large without a large one in the force. Torque: the term's torque on \
         the gas inside the ring's mean radius, Σ m (x a_y − y a_x) (M_sun au²/code time²), ours and theirs: for the AV, \
         the angular momentum it carries out across the ring's middle.\n\n\
         | case | term | particles | median | 99 % | largest (iorig) | tolerance | rms \\|a\\| (theirs) | largest / \\|a_SPH\\| | torque, ours / theirs |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for t in terms {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} |\n",
            t.case,
            t.term,
            t.particles,
            e(t.median),
            e(t.p99),
            e(t.worst),
            t.worst_iorig,
            e(t.tolerance),
            e(t.rms),
            e(t.worst_of_total),
            match (t.torque_ours, t.torque_theirs) {
                (Some(a), Some(b)) => format!(
                    "{} / {}",
                    crate::report::significant_plain(a, 4),
                    crate::report::significant_plain(b, 4)
                ),
                _ => "—".into(),
            },
        ));
    }
    s
}

/// The markdown of the comparison at the end.
pub(crate) fn comparison_markdown(start: &RingState, results: &[CrossResult]) -> String {
    let sig = |x: f64| crate::report::significant_plain(x, 4);
    let step = |h: &Option<RingState>, full: &RingState| match h {
        Some(h) => format!(
            "{:+.1e}, {:.1} %",
            growth(h, start) - growth(full, start),
            100.0 * largest_sigma_difference(h, full)
        ),
        None => "—".into(),
    };
    let mut s = String::from(
        "## Ours against the other code at the end\n\n\
         Δs² difference: ours/theirs − 1. Σ(R): the largest difference in any annulus, in % of the other code's \
         peak. Step error: Δs² with every step criterion halved less Δs² (ours: the Courant and acceleration \
         factors and the orbit fraction; theirs: C_cour and C_force), and the largest Σ difference the halving makes. Accreted: by ours, by theirs, by both \
         (the same particles, by iorig).\n\n\
         | case | our AV terms | Δs² ours | Δs² theirs | difference | largest Σ difference | our step error | their step error | accreted (ours / theirs / both) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results.iter().filter(|r| r.compare_label != "—") {
        let (g_ours, g_theirs) = (growth(&r.ours, start), growth(&r.theirs, start));
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:+.1} % | {:.1} % | {} | {} | {} / {} / {} |\n",
            r.label,
            terms_name(r),
            sig(g_ours),
            sig(g_theirs),
            100.0 * (g_ours / g_theirs - 1.0),
            100.0 * largest_sigma_difference(&r.ours, &r.theirs),
            step(&r.ours_halved, &r.ours),
            step(&r.theirs_halved, &r.theirs),
            r.accreted_ours.len(),
            r.accreted_theirs.len(),
            common(r),
        ));
    }
    s
}

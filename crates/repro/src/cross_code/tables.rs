//! The frames and the markdown of a run.

use super::{CrossCodeExperiment, CrossResult, RingState, growth};
use crate::config::Scale;
use polars::prelude::*;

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
        if r.compare_label != "—" {
            push(&r.compare_label, "Phantom", &r.theirs);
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
        crate::merge::scale_name(scale),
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

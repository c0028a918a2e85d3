//! The frames and the markdown of a run.

use super::{RegionSummary, RobustRow, SwitchValuesExperiment, SwitchValuesResult};
use diagnostics::stats::Summary;

pub(crate) fn summary_columns(rows: &[RegionSummary]) -> Vec<polars::prelude::Column> {
    use polars::prelude::*;
    let mut cols = vec![
        Column::new(
            "disc".into(),
            rows.iter().map(|r| r.disc.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "region".into(),
            rows.iter().map(|r| r.region.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "count".into(),
            rows.iter().map(|r| r.count as u64).collect::<Vec<_>>(),
        ),
    ];
    type Pick = fn(&RegionSummary) -> Summary;
    let quantities: [(&str, Pick); 6] = [
        ("b", |r| r.balsara),
        ("b_zero_where_diverging", |r| r.balsara_zero_where_diverging),
        ("nk", |r| r.nk),
        ("nk_absolute", |r| r.nk_absolute),
        ("cd_alpha_loc", |r| r.cd_alpha_loc),
        ("rec_fraction", |r| r.rec_fraction),
    ];
    for (name, pick) in quantities {
        cols.push(Column::new(
            format!("{name}_mean").into(),
            rows.iter().map(|r| pick(r).mean).collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_median").into(),
            rows.iter().map(|r| pick(r).median).collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_frac_above_0.3").into(),
            rows.iter()
                .map(|r| pick(r).fraction_above_low)
                .collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_frac_above_0.6").into(),
            rows.iter()
                .map(|r| pick(r).fraction_above_high)
                .collect::<Vec<_>>(),
        ));
    }
    cols
}

pub(crate) fn robustness_frame(
    rows: &[RobustRow],
) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
    use polars::prelude::*;
    let f = |name: &str, g: fn(&RobustRow) -> f64| {
        Column::new(name.into(), rows.iter().map(g).collect::<Vec<_>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "sweep".into(),
            rows.iter().map(|r| r.sweep.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "disc".into(),
            rows.iter().map(|r| r.disc.clone()).collect::<Vec<_>>(),
        ),
        f("value", |r| r.value),
        f("b_disk", |r| r.b_disk),
        f("b_conv", |r| r.b_conv),
        f("nk_disk", |r| r.nk_disk),
        f("nk_conv", |r| r.nk_conv),
        f("nk_absolute_conv", |r| r.nk_absolute_conv),
        f("cd_disk", |r| r.cd_disk),
        f("cd_conv", |r| r.cd_conv),
    ])
}

/// The markdown of Table 1 and the sweeps.
pub fn markdown(
    exp: &SwitchValuesExperiment,
    res: &SwitchValuesResult,
    scale: crate::Scale,
) -> String {
    let mut s = format!(
        "# Table 1: switch values on a Keplerian ring ({} particles, settled for {} yr, scale `{}`)\n\n",
        exp.ring.particles,
        exp.settling.years,
        if scale == crate::Scale::Ci {
            "ci"
        } else {
            "paper"
        }
    );
    s.push_str(&format!(
        "While settling, the star accreted {} particles (accretion radius {} au).\n\n",
        res.settle_accreted, exp.settling.accretion_radius
    ));
    let d = &res.settle_dissipation;
    s.push_str(&format!(
        "Which AV term did the work while the ring settled (summed over its samples): the quadratic term β μ² gave {:.1} % of the AV dissipation, the linear term α c̄ μ the rest; with β μ² at full strength on the same pairs (the switch on the linear term only) the dissipation would be {:.2} times as large.\n\n",
        100.0 * d.quadratic_share(),
        d.unswitched_over_switched()
    ));
    s.push_str("Mean over the particles outside (`disk`) and inside (`conv`) the convergence zone; the paper's value in brackets where it has one. Rec surviving: the fraction of the approach speeds in μ_ij that slope-limited reconstruction leaves (1: the standard AV; the time-dependent methods TDV, SPHENIX and G2 integrate α in time and have no snapshot value: their run means are in Tables 2 and 3).\n\n");
    s.push_str("| disc | region | N | B (paper) | B, 0 where ∇·v>0 | NK as printed (paper) | NK, abs | CD10 α_loc (ours) | Rec surviving (ours) | median B | median NK | B>0.3 | B>0.6 | NK>0.3 | NK>0.6 |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &res.regions {
        let disc_key = if r.disc.starts_with("random") {
            "random"
        } else {
            "settled"
        };
        // The paper's settled disc "conv" column is the zone of Sect. 7 (our settled+zone).
        let paper = |q: &str| {
            let applies = (r.region == "disk" && (r.disc == "random" || r.disc == "settled"))
                || (r.disc == "settled+zone" && r.region == "conv");
            if applies {
                crate::paper::table1_value(disc_key, &r.region, q)
                    .map(|v| format!(" ({v})"))
                    .unwrap_or_default()
            } else {
                String::new()
            }
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.3}{} | {:.3} | {:.3}{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.disc,
            r.region,
            r.count,
            r.balsara.mean,
            paper("B"),
            r.balsara_zero_where_diverging.mean,
            r.nk.mean,
            paper("NK"),
            r.nk_absolute.mean,
            r.cd_alpha_loc.mean,
            r.rec_fraction.mean,
            r.balsara.median,
            r.nk.median,
            r.balsara.fraction_above_low,
            r.balsara.fraction_above_high,
            r.nk.fraction_above_low,
            r.nk.fraction_above_high,
        ));
    }
    s.push_str("\n## Robustness (the paper asserts these; ours)\n\n| sweep | disc | value | B disk | B conv | NK disk | NK conv | NK abs conv | CD10 disk | CD10 conv |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &res.robustness {
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.sweep,
            r.disc,
            r.value,
            r.b_disk,
            r.b_conv,
            r.nk_disk,
            r.nk_conv,
            r.nk_absolute_conv,
            r.cd_disk,
            r.cd_conv
        ));
    }
    s.push_str("\n—: no particle in that region (no zone). Sweeps: `particles` and `neighbours` on the random disc without a zone; `amplitude` (fraction of the orbital speed) and `epsilon` (NK's ε) with a zone.\n");
    s
}

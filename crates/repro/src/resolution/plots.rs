//! The resolution study's figures: the members' Σ/Σ₀ profiles, one panel per N with every
//! switch on it (`gap_profiles`), and every quantity against N on a log axis with the
//! realisations' standard error as bars (`against_n`).

use super::Member;
use crate::planet_disc::{PlanetCaseResult, record};
use crate::plots::{DrawResult, PALETTE, png_and_svg};
use diagnostics::stats::Ensemble;
use plotters::coord::Shift;
use plotters::element::ErrorBar;
use plotters::prelude::*;
use std::path::Path;

/// A member's first realisation of each case, from its `records/` (none if it has none).
fn first_realisations(dir: &Path, cases: &[String]) -> anyhow::Result<Vec<PlanetCaseResult>> {
    let folder = dir.join(record::FOLDER);
    let Ok(entries) = std::fs::read_dir(&folder) else {
        return Ok(Vec::new());
    };
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    let mut found = Vec::new();
    for p in paths {
        let r = record::read_any(&p)?;
        if r.realisation == 0 && cases.contains(&r.case_label) {
            found.push(r);
        }
    }
    found.sort_by_key(|r| cases.iter().position(|c| *c == r.case_label));
    Ok(found)
}

/// Draws `gap_profiles` and `against_n` (PNG and SVG) into `out`.
pub(super) fn draw(
    out: &Path,
    members: &[Member],
    results: &Path,
    cases: &[String],
    quantities: &[(String, String)],
) -> anyhow::Result<()> {
    crate::plots::register_font();
    let profiles: Vec<(u64, Vec<PlanetCaseResult>)> = members
        .iter()
        .map(|m| {
            Ok((
                m.particles,
                first_realisations(&results.join(&m.name), cases)?,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let columns = members.len().clamp(1, 4);
    let rows = members.len().div_ceil(columns);
    png_and_svg(
        &out.join("gap_profiles"),
        (420 * columns as u32, 360 * rows as u32),
        &|a| profiles_on(a, &profiles, cases, (rows, columns)),
        &|a| profiles_on(a, &profiles, cases, (rows, columns)),
    )?;
    let mut series = Vec::new();
    for (column, title) in quantities {
        let mut per_case = Vec::new();
        for case in cases {
            let mut points = Vec::new();
            for m in members {
                let values: Vec<f64> = m.values(case, column)?.iter().map(|p| p.1).collect();
                let e = Ensemble::of(&values);
                if e.mean.is_finite() {
                    let se = if e.standard_error.is_finite() {
                        e.standard_error
                    } else {
                        0.0
                    };
                    points.push((m.particles as f64, e.mean, se));
                }
            }
            per_case.push((case.clone(), points));
        }
        series.push((title.clone(), per_case));
    }
    let columns = 4;
    let rows = series.len().div_ceil(columns).max(1);
    png_and_svg(
        &out.join("against_n"),
        (1600, 330 * rows as u32),
        &|a| against_n_on(a, &series, (rows, columns)),
        &|a| against_n_on(a, &series, (rows, columns)),
    )?;
    Ok(())
}

type Profiles = [(u64, Vec<PlanetCaseResult>)];

/// Σ/Σ₀ of a case without the planet's gas (`sigma_without_planet`), or, from a record
/// written before that was kept, of the whole profile (the planet's gas a spike at R_p);
/// NaN where Σ₀ = 0.
fn ratio_of(r: &PlanetCaseResult) -> Vec<f64> {
    let end = if r.numbers.sigma_without_planet.is_empty() {
        &r.profile_end.sigma
    } else {
        &r.numbers.sigma_without_planet
    };
    end.iter()
        .zip(&r.profile_start.sigma)
        .map(|(&s, &s0)| if s0 > 0.0 { s / s0 } else { f64::NAN })
        .collect()
}

fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    profiles: &Profiles,
    cases: &[String],
    grid: (usize, usize),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    for (panel, (n, results)) in area.split_evenly(grid).into_iter().zip(profiles) {
        let Some(first) = results.first() else {
            panel.titled(&format!("N = {n}: no records"), ("sans-serif", 16))?;
            continue;
        };
        let edges = &first.profile_end.edges;
        let (x0, x1) = (edges[0], *edges.last().unwrap_or(&1.0));
        let y_max = results
            .iter()
            .flat_map(ratio_of)
            .filter(|v| v.is_finite())
            .fold(1.0_f64, f64::max)
            .min(4.0);
        let mut chart = ChartBuilder::on(&panel)
            .caption(format!("N = {n}"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(x0..x1, 0.0..y_max * 1.05)?;
        chart
            .configure_mesh()
            .x_desc("R (au)")
            .y_desc("Σ/Σ₀")
            .label_style(("sans-serif", 12))
            .draw()?;
        for r in results {
            let k = cases.iter().position(|c| *c == r.case_label).unwrap_or(0);
            let colour = PALETTE[(k + 1) % PALETTE.len()];
            let line: Vec<(f64, f64)> = r
                .profile_end
                .centres()
                .into_iter()
                .zip(ratio_of(r))
                .filter(|(_, v)| v.is_finite())
                .map(|(x, v)| (x, v.min(y_max * 1.05)))
                .collect();
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))?
                .label(r.case_label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
    }
    area.present()?;
    Ok(())
}

/// Per quantity (title), per case: (N, mean, standard error).
type Series = [(String, Vec<(String, Vec<(f64, f64, f64)>)>)];

fn against_n_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    series: &Series,
    grid: (usize, usize),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    for (panel, (title, per_case)) in area.split_evenly(grid).into_iter().zip(series) {
        let all: Vec<(f64, f64, f64)> = per_case.iter().flat_map(|(_, p)| p.clone()).collect();
        if all.is_empty() {
            panel.titled(&format!("{title}: no values"), ("sans-serif", 14))?;
            continue;
        }
        let n_lo = all.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) / 1.4;
        let n_hi = all.iter().map(|p| p.0).fold(0.0, f64::max) * 1.4;
        let y_lo = all.iter().map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
        let y_hi = all
            .iter()
            .map(|p| p.1 + p.2)
            .fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.08 * (y_hi - y_lo).max(1e-12 * y_hi.abs().max(1e-300));
        // The ticks are the members' N: a log axis's own ticks (powers of ten and their
        // multiples) would label only one of 50 000-500 000.
        // Three significant digits of the panel's span (counts get none).
        let decimals = (2.0 - (y_hi - y_lo + 2.0 * pad).log10().floor()).clamp(0.0, 6.0) as usize;
        let mut ticks: Vec<f64> = all.iter().map(|p| p.0).collect();
        ticks.sort_by(f64::total_cmp);
        ticks.dedup();
        let mut chart = ChartBuilder::on(&panel)
            .caption(title, ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(
                (n_lo..n_hi).log_scale().with_key_points(ticks),
                (y_lo - pad)..(y_hi + pad),
            )?;
        chart
            .configure_mesh()
            .x_desc("N")
            .x_label_formatter(&|v| format!("{:.0}k", v / 1e3))
            .y_label_formatter(&|v| format!("{v:.decimals$}"))
            .label_style(("sans-serif", 11))
            .draw()?;
        for (k, (case, points)) in per_case.iter().enumerate() {
            let colour = PALETTE[(k + 1) % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(2),
                ))?
                .label(case.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            chart.draw_series(points.iter().map(|&(n, v, se)| {
                ErrorBar::new_vertical(n, v - se, v, v + se, colour.filled(), 6)
            }))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    area.present()?;
    Ok(())
}

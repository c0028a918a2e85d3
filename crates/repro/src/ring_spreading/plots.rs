//! Figures of the ring runs: Σ_max(t), the radial variance, the prograde excess against
//! time, and Σ(R) at start and end; each as PNG and SVG.

use super::RingCaseResult;
use crate::plots::{DrawResult, PALETTE, png_and_svg, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One quantity of every case against time: `value` gives (t in yr, y) pairs.
struct Series<'a> {
    caption: &'a str,
    y_desc: &'a str,
    value: &'a dyn Fn(&RingCaseResult) -> Vec<(f64, f64)>,
    legend: SeriesLabelPosition,
}

/// The legend label of a case: α, switch and the options that distinguish it.
fn case_label(r: &RingCaseResult) -> String {
    let mut s = format!("α = {:.1}, {}", r.alpha, r.switch);
    if r.av_only_where_converging {
        s.push_str(" (∇·v<0 only)");
    }
    if r.pressure {
        s.push_str(", pressure");
    }
    s
}

fn time_series_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    results: &[RingCaseResult],
    what: &Series,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    // One curve per case: the mean over its realisations, with a band of ±1 standard
    // deviation when there are several.
    let groups = crate::ensemble::by_case(results);
    type Curve<'r> = (
        &'r RingCaseResult,
        Vec<(f64, f64)>,
        Vec<(f64, f64, f64)>,
        usize,
    );
    let curves: Vec<Curve> = groups
        .iter()
        .map(|g| {
            let series: Vec<Vec<(f64, f64)>> = g.iter().map(|r| (what.value)(r)).collect();
            let len = series.iter().map(Vec::len).min().unwrap_or(0);
            let (mut mean, mut band) = (Vec::new(), Vec::new());
            for k in 0..len {
                let ys: Vec<f64> = series.iter().map(|s| s[k].1).collect();
                let e = diagnostics::stats::Ensemble::of(&ys);
                mean.push((series[0][k].0, e.mean));
                if e.n > 1 {
                    let sd = e.standard_deviation;
                    band.push((series[0][k].0, e.mean - sd, e.mean + sd));
                }
            }
            (g[0], mean, band, g.len())
        })
        .collect();
    let (mut lo, mut hi, mut t_end) = (f64::INFINITY, f64::NEG_INFINITY, 1.0_f64);
    for (_, mean, band, _) in &curves {
        for &(t, y) in mean {
            lo = lo.min(y);
            hi = hi.max(y);
            t_end = t_end.max(t);
        }
        for &(_, a, b) in band {
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    let pad = 0.05 * (hi - lo).max(1e-3);
    let mut chart = ChartBuilder::on(&area)
        .caption(what.caption, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("time (yr)")
        .y_desc(what.y_desc)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    // One colour per physical setup (α, switch, gate), in order of first appearance: a run
    // with pressure takes the colour of the same setup without, and is dashed.
    let setup_of = |r: &RingCaseResult| {
        (
            r.alpha.to_bits(),
            r.switch.clone(),
            r.av_only_where_converging,
        )
    };
    let mut setups = Vec::new();
    for (r, _, _, _) in &curves {
        if !setups.contains(&setup_of(r)) {
            setups.push(setup_of(r));
        }
    }
    for (r, points, band, n) in curves {
        let k = setups.iter().position(|s| *s == setup_of(r)).unwrap_or(0);
        let color = PALETTE[k % PALETTE.len()];
        if !band.is_empty() {
            let outline: Vec<(f64, f64)> = band
                .iter()
                .map(|&(t, a, _)| (t, a))
                .chain(band.iter().rev().map(|&(t, _, b)| (t, b)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                outline,
                color.mix(0.18).filled(),
            )))?;
        }
        let drawn = if r.pressure {
            chart.draw_series(DashedLineSeries::new(points, 8, 5, color.stroke_width(2)))?
        } else {
            chart.draw_series(LineSeries::new(points, color.stroke_width(2)))?
        };
        let dashed = r.pressure;
        let label = if n > 1 {
            format!("{} (mean of {n}, band ±1 s.d.)", case_label(r))
        } else {
            case_label(r)
        };
        drawn.label(label).legend(move |(x, y)| {
            let end = if dashed { x + 9 } else { x + 20 };
            PathElement::new(vec![(x, y), (end, y)], color.stroke_width(2))
        });
    }
    crate::plots::legend(&mut chart, what.legend.clone(), 14)?;
    area.present()?;
    Ok(())
}

fn time_series(results: &[RingCaseResult], stem: &Path, what: &Series) -> anyhow::Result<()> {
    register_font();
    png_and_svg(
        stem,
        (1000, 650),
        &|a| time_series_on(a, results, what),
        &|a| time_series_on(a, results, what),
    )
}

/// Σ_max(t)/Σ_max(0) of every case: `<stem>.png` and `<stem>.svg`.
pub fn sigma_max(results: &[RingCaseResult], stem: &Path) -> anyhow::Result<()> {
    let value = |r: &RingCaseResult| {
        r.times_years
            .iter()
            .zip(&r.sigma_max)
            .map(|(&t, s)| (t, s / r.sigma_max[0]))
            .collect()
    };
    time_series(
        results,
        stem,
        &Series {
            caption: "Peak surface density of the spreading ring",
            y_desc: "Σ_max(t) / Σ_max(0)",
            value: &value,
            legend: SeriesLabelPosition::LowerLeft,
        },
    )
}

/// Growth of the radial variance, 100 (s²(t) − s²(0))/s²(0), of every case.
pub fn variance(results: &[RingCaseResult], stem: &Path) -> anyhow::Result<()> {
    let value = |r: &RingCaseResult| {
        let v0 = r.radial_variance[0];
        r.times_years
            .iter()
            .zip(&r.radial_variance)
            .map(|(&t, v)| (t, 100.0 * (v - v0) / v0))
            .collect()
    };
    time_series(
        results,
        stem,
        &Series {
            caption: "Radial spreading of the ring (no binning)",
            y_desc: "growth of radial variance (%)",
            value: &value,
            legend: SeriesLabelPosition::UpperLeft,
        },
    )
}

/// The prograde excess δA+ − δA− (particle included in its group) of every case against
/// time.
pub fn alignment_excess(results: &[RingCaseResult], stem: &Path) -> anyhow::Result<()> {
    let value = |r: &RingCaseResult| {
        r.alignment_times_years
            .iter()
            .zip(&r.alignments)
            .map(|(&t, a)| (t, a[0].prograde_percent - a[0].retrograde_percent))
            .collect()
    };
    time_series(
        results,
        stem,
        &Series {
            caption: "Prograde excess of particle alignments (dashed: with pressure)",
            y_desc: "δA+ − δA− (% of particles)",
            value: &value,
            legend: SeriesLabelPosition::UpperLeft,
        },
    )
}

fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    chosen: &[&RingCaseResult],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let first = chosen[0];
    let centres = first.profile_start.centres();
    let (x0, x1) = (
        first.profile_start.edges[0],
        *first.profile_start.edges.last().unwrap_or(&1.0),
    );
    let smax = chosen
        .iter()
        .flat_map(|r| r.profile_start.sigma.iter().chain(&r.profile_end.sigma))
        .fold(0.0_f64, |a, &b| a.max(b));
    let mut chart = ChartBuilder::on(&area)
        .caption("Surface density at start and end", ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, 0.0..smax * 1.08)?;
    chart
        .configure_mesh()
        .x_desc("R (au)")
        .y_desc("Σ (M_sun / au²)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .y_label_formatter(&|y| format!("{y:.1e}"))
        .draw()?;
    let start_color = RGBColor(127, 127, 127);
    chart
        .draw_series(LineSeries::new(
            centres
                .iter()
                .zip(&first.profile_start.sigma)
                .map(|(&r, &s)| (r, s)),
            start_color.stroke_width(2),
        ))?
        .label("t = 0 (all cases)")
        .legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], start_color.stroke_width(2))
        });
    for (k, r) in chosen.iter().enumerate() {
        let color = PALETTE[(k + 1) % PALETTE.len()];
        let t = r.times_years.last().copied().unwrap_or(0.0);
        chart
            .draw_series(LineSeries::new(
                centres
                    .iter()
                    .zip(&r.profile_end.sigma)
                    .map(|(&x, &s)| (x, s)),
                color.stroke_width(2),
            ))?
            .label(format!("t = {t:.0} yr, α = {:.1}, {}", r.alpha, r.switch))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

/// Σ(R) at start and end for α = 1 without a switch and with NK (whichever exist), of the
/// first realisation.
pub fn profiles(results: &[RingCaseResult], stem: &Path) -> anyhow::Result<()> {
    register_font();
    let chosen: Vec<&RingCaseResult> = results
        .iter()
        .filter(|r| {
            r.realisation == 0
                && (r.alpha - 1.0).abs() < 1e-9
                && (r.switch == "None" || r.switch == "NK")
                && !r.av_only_where_converging
        })
        .collect();
    let chosen = if chosen.is_empty() {
        results.iter().take(1).collect()
    } else {
        chosen
    };
    if chosen.is_empty() {
        return Ok(());
    }
    png_and_svg(stem, (1000, 650), &|a| profiles_on(a, &chosen), &|a| {
        profiles_on(a, &chosen)
    })
}

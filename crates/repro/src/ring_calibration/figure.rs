//! The figure of a run: s²(t) of every case, one panel per resolution.

use super::{CalibrationExperiment, CalibrationRun};
use plotters::coord::Shift;
use plotters::prelude::*;

/// s²(t) of every case, one panel per resolution.
pub(super) fn series_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (_, _, period) = exp.reference();
    let panels = area.split_evenly((1, exp.run.resolutions.len().max(1)));
    for (panel, &n) in panels.into_iter().zip(&exp.run.resolutions) {
        let mine: Vec<&CalibrationRun> = runs.iter().filter(|r| r.particles == n).collect();
        let all = mine
            .iter()
            .flat_map(|r| r.samples.iter().map(|s| s.radial_variance));
        let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let lo = if lo.is_finite() { 0.95 * lo } else { 0.0 };
        let mut chart = ChartBuilder::on(&panel)
            .caption(format!("N = {n}"), ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..exp.run.orbits, lo..(1.02 * hi).max(lo + 1e-9))?;
        chart
            .configure_mesh()
            .x_desc("t (orbits at R₀)")
            .y_desc("s² (au²)")
            .label_style(("sans-serif", 13))
            .draw()?;
        // One colour per case; the first ring's line is thick and labelled, the others thin.
        for r in &mine {
            let k = exp
                .cases
                .iter()
                .position(|c| c.label == r.case.label)
                .unwrap_or(0);
            let color = crate::plots::PALETTE[k % crate::plots::PALETTE.len()];
            let line = LineSeries::new(
                r.samples
                    .iter()
                    .map(|s| (s.time / period, s.radial_variance)),
                color.stroke_width(if r.realisation == 0 { 2 } else { 1 }),
            );
            let drawn = chart.draw_series(line)?;
            if r.realisation == 0 {
                drawn.label(r.case.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        crate::plots::legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;
    }
    Ok(())
}

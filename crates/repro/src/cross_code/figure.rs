//! The figure of a run: Σ(R) of each case beside the other code's.

use super::{CrossResult, RingState};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Σ(R) of each case beside the other code's.
pub(super) fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    edges: &[f64],
    start: &RingState,
    results: &[CrossResult],
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let centres: Vec<f64> = edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let top = start
        .sigma
        .iter()
        .chain(
            results
                .iter()
                .flat_map(|r| r.ours.sigma.iter().chain(&r.theirs.sigma)),
        )
        .copied()
        .fold(0.0, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "Σ(R): sph-av (solid) and Phantom (dashed)",
            ("sans-serif", 20),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(edges[0]..edges[edges.len() - 1], 0.0..top.max(1e-30))?;
    chart
        .configure_mesh()
        .x_desc("R (au)")
        .y_desc("Σ (M_sun/au²)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let grey = RGBColor(150, 150, 150);
    let line = |sigma: &[f64]| {
        centres
            .iter()
            .copied()
            .zip(sigma.iter().copied())
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(LineSeries::new(line(&start.sigma), grey.stroke_width(1)))?
        .label("initial")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
    for (k, r) in results.iter().enumerate() {
        let color = crate::plots::PALETTE[k % crate::plots::PALETTE.len()];
        chart
            .draw_series(LineSeries::new(line(&r.ours.sigma), color.stroke_width(2)))?
            .label(format!("{} (sph-av)", r.label))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        if r.compare_label != "—" {
            chart
                .draw_series(DashedLineSeries::new(
                    line(&r.theirs.sigma),
                    6,
                    4,
                    color.stroke_width(2),
                ))?
                .label(format!("{} (Phantom)", r.compare_label))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 6, y), (x + 12, y), (x + 18, y)], color)
                });
        }
    }
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    Ok(())
}

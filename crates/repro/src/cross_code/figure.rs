//! The figure of a run: Σ(R) of each case beside the other code's.

use super::{CrossResult, RingState};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The panels of the figure: one per run of the other code (cases set beside the same run
/// share it), in case order; a case set beside none has a panel of its own.
fn panels(results: &[CrossResult]) -> Vec<Vec<&CrossResult>> {
    let mut out: Vec<Vec<&CrossResult>> = Vec::new();
    for r in results {
        match out
            .iter_mut()
            .find(|p| r.compare_label != "—" && p[0].compare_label == r.compare_label)
        {
            Some(p) => p.push(r),
            None => out.push(vec![r]),
        }
    }
    out
}

/// The figure's size in pixels: two panels a row.
pub(super) fn size(results: &[CrossResult]) -> (u32, u32) {
    let n = panels(results).len() as u32;
    let columns = n.clamp(1, 2);
    (620 * columns, 460 * n.div_ceil(columns))
}

/// Σ(R) of each case beside the other code's run, a panel per run of the other code: the
/// initial state (grey), the other code's run (black, dashed) and its run with halved steps
/// (grey, dashed), ours (colours, solid) and ours with halved steps (thin).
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
    let groups = panels(results);
    let columns = groups.len().clamp(1, 2);
    let areas = area.split_evenly((groups.len().div_ceil(columns), columns));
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
    let line = |sigma: &[f64]| {
        centres
            .iter()
            .copied()
            .zip(sigma.iter().copied())
            .collect::<Vec<_>>()
    };
    for (panel, group) in areas.iter().zip(&groups) {
        let theirs = group[0];
        let title = if theirs.compare_label == "—" {
            theirs.label.clone()
        } else {
            format!("Phantom: {}", theirs.compare_label)
        };
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(edges[0]..edges[edges.len() - 1], 0.0..top.max(1e-30))?;
        chart
            .configure_mesh()
            .x_desc("R (au)")
            .y_desc("Σ (M_sun/au²)")
            .label_style(("sans-serif", 12))
            .draw()?;
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(LineSeries::new(line(&start.sigma), grey.stroke_width(1)))?
            .label("initial")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
        if theirs.compare_label != "—" {
            chart
                .draw_series(DashedLineSeries::new(
                    line(&theirs.theirs.sigma),
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))?
                .label("Phantom")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2))
                });
            if let Some(h) = &theirs.theirs_halved {
                chart
                    .draw_series(DashedLineSeries::new(
                        line(&h.sigma),
                        3,
                        3,
                        grey.stroke_width(2),
                    ))?
                    .label("Phantom, steps halved")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(2))
                    });
            }
        }
        for r in group {
            let k = results
                .iter()
                .position(|o| std::ptr::eq(o, *r))
                .unwrap_or(0);
            // The palette without its first colour, black, which is the other code's.
            let color = crate::plots::PALETTE[1 + k % (crate::plots::PALETTE.len() - 1)];
            chart
                .draw_series(LineSeries::new(line(&r.ours.sigma), color.stroke_width(2)))?
                .label(format!("sph-av: {}", super::terms_name(r)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            if let Some(h) = &r.ours_halved {
                chart
                    .draw_series(LineSeries::new(line(&h.sigma), color.stroke_width(1)))?
                    .label("  its steps halved")
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            }
        }
        crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 11)?;
    }
    Ok(())
}

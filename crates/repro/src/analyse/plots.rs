//! The two figures of one analysed snapshot, each a quadrant of the disc (x, y ≥ 0, out to
//! the largest radius) seen from +z: the Balsara classes as in Fig. 1 (B > 0.3 green,
//! B > 0.6 red) and the aligned groups as Fig. 3's map draws them (`alignments::map_on`:
//! prograde red crosses, retrograde black circles; the particle counted in its group).

use super::{Input, Measured};
use crate::alignments::map_on;
use crate::plots::{DrawResult, png_and_svg, register_font};
use crate::ring_spreading::MapWindow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A particle in the quadrant: its (x, y), its B (if measured) and its cc (if measured).
type Point = (f64, f64, Option<f64>, Option<f64>);

fn quadrant<const D: usize>(input: &Input<D>, m: &Measured) -> (Vec<Point>, f64) {
    let extent = input
        .position
        .iter()
        .map(|x| x[0].hypot(x[1]))
        .fold(0.0, f64::max)
        * 1.02;
    let points = input
        .position
        .iter()
        .enumerate()
        .filter(|(_, x)| x[0] >= 0.0 && x[1] >= 0.0)
        .map(|(i, x)| {
            (
                x[0],
                x[1],
                m.switches.as_ref().map(|s| s.balsara[i]),
                m.cc_with_self[i],
            )
        })
        .collect();
    (points, extent)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    points: &[Point],
    extent: f64,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..extent, 0.0..extent)?;
    chart
        .configure_mesh()
        .x_desc("x (au)")
        .y_desc("y (au)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let grey = RGBColor(185, 185, 185);
    chart.draw_series(
        points
            .iter()
            .map(|&(x, y, _, _)| Circle::new((x, y), 1, grey.filled())),
    )?;
    let green = RGBColor(0, 160, 0);
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.2.is_some_and(|b| b > 0.3 && b <= 0.6))
                .map(|&(x, y, _, _)| Circle::new((x, y), 2, green.filled())),
        )?
        .label("0.3 < B ≤ 0.6")
        .legend(move |(x, y)| Circle::new((x, y), 3, green.filled()));
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.2.is_some_and(|b| b > 0.6))
                .map(|&(x, y, _, _)| Circle::new((x, y), 2, RED.filled())),
        )?
        .label("B > 0.6")
        .legend(|(x, y)| Circle::new((x, y), 3, RED.filled()));
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    Ok(())
}

/// Draws `<base>_balsara.{png,svg}` (where B was measured) and `<base>_alignments.{png,svg}`.
pub fn draw<const D: usize>(input: &Input<D>, m: &Measured, base: &Path) -> anyhow::Result<()> {
    register_font();
    let (points, extent) = quadrant(input, m);
    let name = input
        .path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let projected = if D == 3 { ", projected on z = 0" } else { "" };
    let with = |suffix: &str| super::sibling(base, suffix);
    let size = (800, 800);
    let window = MapWindow {
        x: [0.0, extent],
        y: [0.0, extent],
    };
    let cc: Vec<(f64, f64, Option<f64>)> = points.iter().map(|p| (p.0, p.1, p.3)).collect();
    let title = format!("{name}: linear alignments{projected}");
    png_and_svg(
        &with("_alignments"),
        size,
        &|a| map_on(&a, &window, &cc, 0.5, &title),
        &|a| map_on(&a, &window, &cc, 0.5, &title),
    )?;
    if m.switches.is_some() {
        let title = format!("{name}: Balsara factor B{projected}");
        png_and_svg(
            &with("_balsara"),
            size,
            &|a| panel(&a, &points, extent, &title),
            &|a| panel(&a, &points, extent, &title),
        )?;
    }
    Ok(())
}

//! Figure 5's drawings: the Σ maps side by side on one colour scale, and the Σ/Σ₀ profiles.

use diagnostics::map::Grid;
use diagnostics::profile::Profile;
use plotters::coord::Shift;
use plotters::prelude::*;
use sph_core::Vector;

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The grid averaged over blocks of `k` × `k` cells (edge blocks over what they hold).
pub(super) fn coarsen(g: &Grid, k: usize) -> Grid {
    if k <= 1 {
        return g.clone();
    }
    let (nx, ny) = (g.nx.div_ceil(k), g.ny.div_ceil(k));
    let mut value = vec![0.0; nx * ny];
    let mut count = vec![0usize; nx * ny];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let c = (iy / k) * nx + ix / k;
            value[c] += g.value[iy * g.nx + ix];
            count[c] += 1;
        }
    }
    value
        .iter_mut()
        .zip(&count)
        .for_each(|(v, &c)| *v /= c.max(1) as f64);
    Grid {
        x: g.x,
        y: g.y,
        nx,
        ny,
        value,
    }
}

/// A colour for log10 Σ between `lo` and `hi` (dark blue → yellow).
fn colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    let stops = [
        (0.0, (13.0, 8.0, 135.0)),
        (0.25, (126.0, 3.0, 168.0)),
        (0.5, (204.0, 71.0, 120.0)),
        (0.75, (248.0, 149.0, 64.0)),
        (1.0, (240.0, 249.0, 33.0)),
    ];
    let k = stops
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let (t0, c0) = stops[k];
    let (t1, c1) = stops[k + 1];
    let u = (t - t0) / (t1 - t0);
    let mix = |a: f64, b: f64| (a + u * (b - a)).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

pub(super) fn maps_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    maps: &[(String, Grid, Vector<2>)],
    range: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (panels, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 130);
    for (panel, (title, grid, planet)) in panels.split_evenly((1, maps.len())).iter().zip(maps) {
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(grid.x[0]..grid.x[1], grid.y[0]..grid.y[1])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (au)")
            .y_desc("y (au)")
            .label_style(("sans-serif", 12))
            .draw()?;
        let (dx, dy) = (
            (grid.x[1] - grid.x[0]) / grid.nx as f64,
            (grid.y[1] - grid.y[0]) / grid.ny as f64,
        );
        chart.draw_series((0..grid.ny).flat_map(|iy| {
            (0..grid.nx).map(move |ix| {
                let v = grid.value[iy * grid.nx + ix];
                let l = if v > 0.0 { v.log10() } else { range.0 };
                let (x0, y0) = (grid.x[0] + ix as f64 * dx, grid.y[0] + iy as f64 * dy);
                Rectangle::new(
                    [(x0, y0), (x0 + dx, y0 + dy)],
                    colour(l, range.0, range.1).filled(),
                )
            })
        }))?;
        chart.draw_series(std::iter::once(Circle::new(
            (planet[0], planet[1]),
            6,
            WHITE.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Cross::new(
            (0.0, 0.0),
            5,
            WHITE.stroke_width(2),
        )))?;
    }
    // Colour bar: log10 Σ in M_sun/au².
    let mut cb = ChartBuilder::on(&bar)
        .margin(10)
        .margin_top(40)
        .y_label_area_size(60)
        .caption("log Σ", ("sans-serif", 14))
        .build_cartesian_2d(0.0..1.0, range.0..range.1)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| format!("{v:.1}"))
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = range.0 + (range.1 - range.0) * k as f64 / steps as f64;
        let b = range.0 + (range.1 - range.0) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour(0.5 * (a + b), range.0, range.1).filled(),
        )
    }))?;
    area.present()?;
    Ok(())
}

/// Σ(R) of each labelled profile beside the initial one (dashed), the orbit at `a` marked.
pub(super) fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    start: &Profile,
    profiles: &[(String, &Profile)],
    a: f64,
    caption: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (x0, x1) = (start.edges[0], *start.edges.last().unwrap_or(&1.0));
    let y_max = profiles
        .iter()
        .flat_map(|(_, p)| p.sigma.iter())
        .chain(&start.sigma)
        .fold(0.0_f64, |m, &v| m.max(v));
    let mut chart = ChartBuilder::on(&area)
        .caption(caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, 0.0..y_max * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("R (au)")
        .y_desc("Σ (M_sun/au²)")
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    let line = |p: &Profile| -> Vec<(f64, f64)> {
        p.centres()
            .into_iter()
            .zip(p.sigma.iter().copied())
            .collect()
    };
    chart
        .draw_series(DashedLineSeries::new(
            line(start),
            6,
            4,
            BLACK.stroke_width(1),
        ))?
        .label("initial")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
    ];
    for (k, (label, profile)) in profiles.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(LineSeries::new(line(profile), c.stroke_width(2)))?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(a, 0.0), (a, y_max)],
        BLACK.mix(0.4).stroke_width(1),
    )))?;
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
    area.present()?;
    Ok(())
}

//! Figures 1 and 4 of the paper: maps of the switch values around a convergence zone.
//!
//! - Figure 1: a quadrant of the *random* ring face-on, every particle a small grey dot,
//!   B > 0.3 green, B > 0.6 red, the convergence zone about (7, 7) au outlined.
//! - Figure 4: the *settled* ring around the zone at (−5.6, 7.6) au, B (top) and NK (bottom),
//!   crosses for values > 0.2, green > 0.5, blue > 0.8.
//!
//! The experiment file has the sections of a `switch_values` file plus `[figure]`.

use super::{SwitchValuesExperiment, add_convergence, measure, settle, zone_members};
use crate::config::Meta;
use crate::ic::gaussian_ring;
use crate::validate::Checker;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::{Vector, units};
use std::path::Path;

/// `[figure]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figure {
    /// "fig1" (random ring, B map of a quadrant) or "fig4" (settled ring, B and NK panels).
    pub which: String,
    /// Window: x range and y range (au).
    pub x: [f64; 2],
    pub y: [f64; 2],
}

/// A `switch_map` experiment: a `switch_values` file with a `[figure]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchMapExperiment {
    pub figure: Figure,
    #[serde(flatten)]
    pub values: SwitchValuesExperiment,
}

impl SwitchMapExperiment {
    fn meta(&self) -> &Meta {
        &self.values.experiment
    }
}

impl crate::validate::Validate for SwitchMapExperiment {
    /// Checks every value: those of the `switch_values` sections and the figure's.
    fn validate(&self, c: &Checker) -> Result<(), crate::ConfigError> {
        self.values.check(c)?;
        let f = &self.figure;
        if f.which != "fig1" && f.which != "fig4" {
            return Err(c.invalid(
                "figure.which",
                format!("{:?}", f.which),
                "\"fig1\" or \"fig4\"",
            ));
        }
        c.interval("figure.x", f.x)?;
        c.interval("figure.y", f.y)
    }

    fn at_ci_scale(&self) -> Self {
        Self {
            figure: self.figure.clone(),
            values: self.values.at_scale(crate::Scale::Ci),
        }
    }
}

/// Reads and validates a `switch_map` experiment, at the paper's scale and at the CI scale.
pub fn parse(text: &str, file: &Path) -> Result<SwitchMapExperiment, crate::ConfigError> {
    crate::validate::parse_validated(text, file)
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

struct MapData<'a> {
    position: &'a [Vector<2>],
    value: &'a [f64],
    zone_centre: Vector<2>,
    zone_radius: f64,
    title: String,
}

fn map_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    d: &MapData,
    fig: &Figure,
    fig1_style: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(&d.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(fig.x[0]..fig.x[1], fig.y[0]..fig.y[1])?;
    chart
        .configure_mesh()
        .x_desc("x (au)")
        .y_desc("y (au)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let inside = |x: &Vector<2>| {
        x[0] >= fig.x[0] && x[0] <= fig.x[1] && x[1] >= fig.y[0] && x[1] <= fig.y[1]
    };
    let grey = RGBColor(170, 170, 170);
    let green = RGBColor(0, 160, 0);
    let points: Vec<(f64, f64, f64)> = d
        .position
        .iter()
        .zip(d.value)
        .filter(|(x, _)| inside(x))
        .map(|(x, &v)| (x[0], x[1], v))
        .collect();
    chart.draw_series(
        points
            .iter()
            .map(|&(x, y, _)| Circle::new((x, y), 1, grey.filled())),
    )?;
    if fig1_style {
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.2 > 0.3 && p.2 <= 0.6)
                    .map(|&(x, y, _)| Circle::new((x, y), 2, green.filled())),
            )?
            .label("B > 0.3")
            .legend(move |(x, y)| Circle::new((x, y), 3, green.filled()));
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.2 > 0.6)
                    .map(|&(x, y, _)| Circle::new((x, y), 2, RED.filled())),
            )?
            .label("B > 0.6")
            .legend(|(x, y)| Circle::new((x, y), 3, RED.filled()));
    } else {
        for (lo, hi, color, label) in [
            (0.2, 0.5, BLACK, "> 0.2"),
            (0.5, 0.8, green, "> 0.5"),
            (0.8, f64::INFINITY, BLUE, "> 0.8"),
        ] {
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|p| p.2 > lo && p.2 <= hi)
                        .map(move |&(x, y, _)| Cross::new((x, y), 4, color.stroke_width(2))),
                )?
                .label(label)
                .legend(move |(x, y)| Cross::new((x, y), 4, color.stroke_width(2)));
        }
    }
    // The convergence zone, outlined.
    let ring: Vec<(f64, f64)> = (0..=64)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / 64.0;
            (
                d.zone_centre[0] + d.zone_radius * t.cos(),
                d.zone_centre[1] + d.zone_radius * t.sin(),
            )
        })
        .collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            ring,
            BLUE.mix(0.7).stroke_width(1),
        )))?
        .label("convergence zone")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(1)));
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    // Rotation sense: anticlockwise about the star at the origin.
    let (cx, cy) = (
        fig.x[0] + 0.06 * (fig.x[1] - fig.x[0]),
        fig.y[0] + 0.06 * (fig.y[1] - fig.y[0]),
    );
    chart.draw_series(std::iter::once(Text::new(
        "rotation: anticlockwise about (0, 0)",
        (cx, cy),
        ("sans-serif", 13),
    )))?;
    Ok(())
}

fn draw(stem: &Path, panels: &[MapData], fig: &Figure, fig1_style: bool) -> anyhow::Result<()> {
    crate::plots::register_font();
    let (w, h) = (800u32, 800u32 * panels.len() as u32);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let go = |area: DrawingArea<BitMapBackend, Shift>| -> DrawResult {
        area.fill(&WHITE)?;
        for (a, d) in area.split_evenly((panels.len(), 1)).iter().zip(panels) {
            map_on(a, d, fig, fig1_style)?;
        }
        area.present()?;
        Ok(())
    };
    go(BitMapBackend::new(&png, (w, h)).into_drawing_area())
        .map_err(|e| anyhow::anyhow!("drawing {}: {e}", png.display()))?;
    let go_svg = |area: DrawingArea<SVGBackend, Shift>| -> DrawResult {
        area.fill(&WHITE)?;
        for (a, d) in area.split_evenly((panels.len(), 1)).iter().zip(panels) {
            map_on(a, d, fig, fig1_style)?;
        }
        area.present()?;
        Ok(())
    };
    go_svg(SVGBackend::new(&svg, (w, h)).into_drawing_area())
        .map_err(|e| anyhow::anyhow!("drawing {}: {e}", svg.display()))?;
    Ok(())
}

/// Runs a `switch_map` experiment file and writes its figure(s).
pub fn repro(file: &Path, root: &Path, opts: &crate::runner::RunOptions) -> anyhow::Result<String> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = parse(&text, file)?;
    let start = std::time::Instant::now();
    let v = exp.values.at_scale(opts.scale);
    let seed = opts.seed.unwrap_or(v.experiment.seed);
    let out = opts.output_dir(root, &exp.meta().name);
    std::fs::create_dir_all(&out)?;
    let progress = crate::runner::Progress::new(opts.progress);
    let fig = exp.figure.clone();
    let summary = crate::runner::with_threads(opts.threads, || -> anyhow::Result<String> {
        let random = gaussian_ring(&v.ring, seed);
        let (snap, centre_point) = if fig.which == "fig1" {
            (random, v.zone.random_centre)
        } else {
            let bar = progress.bar("settling", v.settling.years.round() as u64);
            (settle(&v, &random, &bar)?.0, v.zone.settled_centre)
        };
        let mut lines = String::new();
        super::ring_snapshot(&v, &snap)?.write(&out.join("snapshots").join(format!(
            "{}.parquet",
            if fig.which == "fig1" {
                "random"
            } else {
                "settled"
            }
        )))?;
        let (c, members) = zone_members(&snap.0, centre_point, v.zone.members);
        let readings = [
            (
                "",
                v.zone.amplitude,
                format!("{} % of v_K", 100.0 * v.zone.amplitude),
            ),
            (
                "_absolute_speed",
                units::kms_to_code(v.zone.absolute_speed_kms) / snap.1[c].norm(),
                format!("{} km/s", v.zone.absolute_speed_kms),
            ),
        ];
        for (suffix, amplitude, label) in readings {
            let mut vel = snap.1.clone();
            add_convergence(&snap.0, &mut vel, c, &members, amplitude);
            let h0 = crate::ic::ring_initial_h(&v.ring, v.numerics.neighbours, snap.2[0]);
            let values = measure(
                &v,
                v.numerics.neighbours,
                snap.0.clone(),
                vel,
                snap.2.clone(),
                h0,
            )?;
            let radius = members
                .iter()
                .map(|&j| (snap.0[j] - snap.0[c]).norm())
                .fold(0.0, f64::max);
            let base = MapData {
                position: &snap.0,
                value: &values.balsara,
                zone_centre: snap.0[c],
                zone_radius: radius,
                title: String::new(),
            };
            let stem = out.join(format!("{}{}", fig.which, suffix));
            if fig.which == "fig1" {
                draw(
                    &stem,
                    &[MapData {
                        title: format!("Random ring: B, convergence {label}"),
                        ..base
                    }],
                    &fig,
                    true,
                )?;
            } else {
                let b = MapData {
                    title: format!("Settled ring: B, convergence {label}"),
                    ..base
                };
                let nk = MapData {
                    value: &values.nk,
                    title: format!("Settled ring: NK, convergence {label}"),
                    position: &snap.0,
                    zone_centre: snap.0[c],
                    zone_radius: radius,
                };
                draw(&stem, &[b, nk], &fig, false)?;
            }
            lines.push_str(&format!(
                "{}: wrote {}.png and .svg (convergence {label})\n",
                fig.which,
                stem.display()
            ));
        }
        Ok(lines)
    })??;
    let record = toml::toml! {
        experiment = (exp.meta().name.clone())
        seed = (seed as i64)
        git_commit = (crate::runner::git_commit())
        scale = (opts.scale.name())
        total_wall_seconds = (start.elapsed().as_secs_f64())
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok(summary)
}

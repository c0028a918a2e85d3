//! Figure 5 as its runs go: the Σ map and Σ(R) of every particle snapshot that the running
//! parts of a `planet_disc` file have written (`<part>/snapshots/*.parquet`, one every
//! `[output] snapshot_interval_years`), drawn case beside case on one colour scale for all
//! times, with the gap and wake numbers at each time. An unfinished run thus shows the
//! paper's figure at the time it reached; the numbers are those a finished case reports
//! (`numbers`), taken from the snapshot's particles instead of the simulation's.
//!
//! Writes into `out`: `<name>_t<years>yr.png` per time (maps above, profiles below),
//! `progress.csv` (one row per time and case), `progress_profiles.csv` (Σ and Σ/Σ₀ per annulus)
//! and `progress.md` (the table the README quotes).

use super::maps::{maps_on, profiles_on};
use super::numbers::{PlanetNumbers, disc_profile, numbers};
use super::{PlanetExperiment, PlanetMotion};
use anyhow::Context;
use diagnostics::map::{Grid, surface_density_grid};
use diagnostics::profile::Profile;
use plotters::prelude::*;
use polars::prelude::*;
use sph_core::{Particles, Vector, units};
use std::path::{Path, PathBuf};

/// One snapshot of one case, measured.
struct Measured {
    label: String,
    time_years: f64,
    particles: usize,
    profile: Profile,
    numbers: PlanetNumbers,
    map: Grid,
    planet: Vector<2>,
}

/// The snapshots under each part (`<part>/snapshots/*.parquet`) whose file names are those
/// the cases of `exp` write (`<label>_t<years>yr.parquet`), with their case labels.
fn snapshots_of(
    exp: &PlanetExperiment,
    parts: &[PathBuf],
) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let n = exp.experiment.seeds;
    let labels: Vec<String> = exp
        .cases
        .iter()
        .flat_map(|c| (0..n).map(move |k| crate::config::realisation_label(&c.label, k, n)))
        .collect();
    let mut found = Vec::new();
    for part in parts {
        let dir = part.join("snapshots");
        let entries = std::fs::read_dir(&dir)
            .with_context(|| format!("{}: no snapshots folder (a part's --out)", dir.display()))?;
        for entry in entries {
            let path = entry?.path();
            let Some(name) = path.file_name().and_then(|s| s.to_str()) else {
                continue;
            };
            if !name.ends_with("yr.parquet") {
                continue;
            }
            let Some((stem, _)) = name.rsplit_once("_t") else {
                continue;
            };
            if let Some(label) = labels
                .iter()
                .find(|l| crate::validate::file_label(l) == stem)
            {
                found.push((label.clone(), path));
            }
        }
    }
    if found.is_empty() {
        anyhow::bail!(
            "no snapshot of {}'s cases under {}",
            exp.experiment.name,
            parts
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(found)
}

/// Reads one snapshot and measures it as a finished case is measured.
fn measure(
    exp: &PlanetExperiment,
    start: &Profile,
    label: &str,
    path: &Path,
) -> anyhow::Result<Measured> {
    let snap = crate::snapshot::read(path)?;
    if snap.dimensions != 2 || snap.av_multiplier.is_empty() {
        anyhow::bail!(
            "{}: a planet-disc snapshot is 2D with an av_multiplier column",
            path.display()
        );
    }
    if snap.id.len() > exp.disc.particles {
        anyhow::bail!(
            "{}: {} particles, more than the experiment's disc ({}): another scale (--scale)",
            path.display(),
            snap.id.len(),
            exp.disc.particles
        );
    }
    let x = snap.positions::<2>();
    let mut p = Particles::new(x, snap.velocities::<2>(), snap.mass.clone(), 1.0)?;
    p.smoothing_length.clone_from(&snap.smoothing_length);
    p.av_multiplier.clone_from(&snap.av_multiplier);
    // The planet's position is not in the snapshot: on a prescribed circular orbit it is the
    // orbit's at the snapshot's time.
    let planet = match exp.planet.motion {
        PlanetMotion::Circular => {
            exp.point_masses()[1].position::<2>(units::years_to_code(snap.time_years))
        }
        PlanetMotion::Integrated => anyhow::bail!(
            "{}: the planet's position is not in its snapshots when it is integrated \
             (planet.motion = \"integrated\"): progress maps need motion = \"circular\"",
            exp.experiment.name
        ),
    };
    let profile = disc_profile(exp, &p.position, &p.mass);
    let numbers = numbers(exp, start, &profile, &p, planet);
    let map = surface_density_grid(
        exp.numerics.kernel,
        &p.position,
        &p.mass,
        &p.smoothing_length,
        exp.map_grid(),
    );
    Ok(Measured {
        label: label.to_owned(),
        time_years: snap.time_years,
        particles: p.len(),
        profile,
        numbers,
        map,
        planet,
    })
}

/// Draws and tabulates every snapshot of `parts` (see the module documentation); returns
/// the markdown table.
pub fn progress(
    exp: &PlanetExperiment,
    seed: u64,
    parts: &[PathBuf],
    out: &Path,
) -> anyhow::Result<String> {
    let found = snapshots_of(exp, parts)?;
    std::fs::create_dir_all(out)?;
    // Σ₀: the disc as drawn (realisation 0's seed, as the parts' first realisation).
    let (x0, _, m0) = crate::ic::power_law_disc(&exp.disc, seed);
    let start = disc_profile(exp, &x0, &m0);
    let mut measured = found
        .iter()
        .map(|(label, path)| measure(exp, &start, label, path))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let order = |l: &str| exp.cases.iter().position(|c| l.starts_with(&c.label));
    measured.sort_by(|a, b| {
        a.time_years
            .total_cmp(&b.time_years)
            .then(order(&a.label).cmp(&order(&b.label)))
            .then(a.label.cmp(&b.label))
    });
    // One colour scale for every time: three decades below the highest Σ of any map.
    let peak = measured
        .iter()
        .flat_map(|m| m.map.value.iter())
        .fold(0.0_f64, |a, &b| a.max(b));
    if !(peak > 0.0 && peak.is_finite()) {
        anyhow::bail!("the snapshots' Σ maps hold no positive finite value: nothing to draw");
    }
    let range = (peak.log10() - 3.0, peak.log10());
    crate::plots::register_font();
    let a = exp.planet.orbit_radius;
    let times = {
        let mut t: Vec<f64> = measured.iter().map(|m| m.time_years).collect();
        t.dedup_by(|x, y| (*x - *y).abs() < 1e-6);
        t
    };
    for &t in &times {
        let now: Vec<&Measured> = measured
            .iter()
            .filter(|m| (m.time_years - t).abs() < 1e-6)
            .collect();
        let maps: Vec<(String, Grid, Vector<2>)> = now
            .iter()
            .map(|m| {
                (
                    format!("{}, t = {t:.0} yr", m.label),
                    m.map.clone(),
                    m.planet,
                )
            })
            .collect();
        let profiles: Vec<(String, &Profile)> =
            now.iter().map(|m| (m.label.clone(), &m.profile)).collect();
        let width = 130 + 520 * maps.len() as u32;
        let path = out.join(format!("{}_t{t:04.0}yr.png", exp.experiment.name));
        let caption = format!("Azimuthally averaged surface density at {t:.0} yr");
        let area = BitMapBackend::new(&path, (width.max(1000), 1060)).into_drawing_area();
        let (top, bottom) = area.split_vertically(560);
        maps_on(top, &maps, range).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        profiles_on(bottom, &start, &profiles, a, &caption)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        area.present()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    write_tables(exp, &start, &measured, out)?;
    Ok(markdown(exp, &measured))
}

/// The gap floor, troughs and width of a measurement (NaN where it has none).
fn gap_numbers(n: &PlanetNumbers) -> [f64; 4] {
    [
        n.gap_floor(),
        n.trough(|g| g.inner).0,
        n.trough(|g| g.outer).0,
        n.width_half_depth(),
    ]
}

fn write_tables(
    exp: &PlanetExperiment,
    start: &Profile,
    measured: &[Measured],
    out: &Path,
) -> anyhow::Result<()> {
    let col = |name: &str, f: &dyn Fn(&Measured) -> f64| {
        Column::new(name.into(), measured.iter().map(f).collect::<Vec<f64>>())
    };
    let mut columns = vec![
        col("time_yr", &|m| m.time_years),
        Column::new(
            "case".into(),
            measured.iter().map(|m| m.label.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            measured
                .iter()
                .map(|m| m.particles as u64)
                .collect::<Vec<_>>(),
        ),
        col("gap_depth", &|m| m.numbers.gap_depth),
        col("gap_floor", &|m| gap_numbers(&m.numbers)[0]),
        col("trough_inner", &|m| gap_numbers(&m.numbers)[1]),
        col("trough_outer", &|m| gap_numbers(&m.numbers)[2]),
        col("gap_width_half_depth_au", &|m| gap_numbers(&m.numbers)[3]),
        col("gap_width_au", &|m| m.numbers.gap_width),
        col("mean_multiplier_away", &|m| m.numbers.multiplier_away),
        col("mean_multiplier_wake", &|m| m.numbers.multiplier_wake),
    ];
    for (k, radius) in exp.output.wake_radii.iter().enumerate() {
        columns.push(col(&format!("wake_contrast_{radius}au"), &|m| {
            m.numbers.wake_contrast[k]
        }));
    }
    let mut frame = DataFrame::new_infer_height(columns)?;
    crate::report::write_frame(&mut frame, out, "progress")?;
    // Σ and Σ/Σ₀ (Σ without the gas within 2 R_H of the planet over the initial Σ).
    let (mut t, mut case, mut r_in, mut r_out, mut sigma, mut ratio) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for m in measured {
        for k in 0..m.profile.sigma.len() {
            t.push(m.time_years);
            case.push(m.label.clone());
            r_in.push(m.profile.edges[k]);
            r_out.push(m.profile.edges[k + 1]);
            sigma.push(m.profile.sigma[k]);
            let s0 = start.sigma[k];
            ratio.push(if s0 > 0.0 {
                m.numbers.sigma_without_planet[k] / s0
            } else {
                f64::NAN
            });
        }
    }
    let mut profiles = DataFrame::new_infer_height(vec![
        Column::new("time_yr".into(), t),
        Column::new("case".into(), case),
        Column::new("r_inner_au".into(), r_in),
        Column::new("r_outer_au".into(), r_out),
        Column::new("sigma_msun_per_au2".into(), sigma),
        Column::new("sigma_over_sigma0_without_planet".into(), ratio),
    ])?;
    crate::report::write_frame(&mut profiles, out, "progress_profiles")?;
    Ok(())
}

/// One row per time and case: the gap's floor and troughs, the mean multiplier, the
/// contrast of the inner and outer wake circles nearest the orbit.
fn markdown(exp: &PlanetExperiment, measured: &[Measured]) -> String {
    let fmt = |v: f64| {
        if v.is_finite() {
            format!("{v:.3}")
        } else {
            "—".to_owned()
        }
    };
    let mut s = format!(
        "| t (yr) | case | N | Σ/Σ₀ at orbit | gap floor | inner trough | outer trough | width at half depth (au) | mean f away | mean f wake | wake contrast at {} au |\n",
        exp.output
            .wake_radii
            .iter()
            .map(|r| r.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for m in measured {
        let g = gap_numbers(&m.numbers);
        s.push_str(&format!(
            "| {:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.time_years,
            m.label,
            m.particles,
            fmt(m.numbers.gap_depth),
            fmt(g[0]),
            fmt(g[1]),
            fmt(g[2]),
            fmt(g[3]),
            fmt(m.numbers.multiplier_away),
            fmt(m.numbers.multiplier_wake),
            m.numbers
                .wake_contrast
                .iter()
                .map(|&c| fmt(c))
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    s
}

//! The planet's spiral wake where linear theory puts it, on planet-disc snapshots.
//!
//! ```text
//! cargo run -p repro --example wake_shape -- EXPERIMENT.toml SNAPSHOT.parquet...
//! ```
//!
//! For each of the experiment's wake radii, Σ interpolated at 720 azimuths on the circle
//! (as the run's wake contrast samples it), without the samples within 2 R_H of the
//! planet: the densest point's azimuth from the planet beside the linear wake's
//! ([`diagnostics::wake::linear_wake_azimuth`], the disc's H/R at the orbit, isothermal),
//! their ratio, and the densest point's contrast (Σ over the circle's mean), beside the
//! run's own measure (the same with the planet's gas kept). The planet is where its
//! prescribed circular orbit puts it at the snapshot's time.

use anyhow::{Context, bail};
use diagnostics::map::interpolate_on_circles;
use diagnostics::wake::{circle_peak, linear_wake_azimuth};
use repro::planet_disc::{PlanetExperiment, PlanetMotion, WAKE_SAMPLES, aspect_ratio_at_orbit};
use sph_core::{Vector, units};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        bail!("usage: wake_shape EXPERIMENT.toml SNAPSHOT.parquet...");
    }
    let file = Path::new(&args[0]);
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = PlanetExperiment::parse(&text, file)?;
    if exp.planet.motion != PlanetMotion::Circular {
        bail!(
            "{}: the planet's position is known here for `motion = \"circular\"` only",
            file.display()
        );
    }
    let planet = exp.point_masses()[1];
    let hill = exp.planet_mass_and_hill_radius().1;
    let orbit = exp.planet.orbit_radius;
    let aspect_ratio = aspect_ratio_at_orbit(&exp);
    println!(
        "H/R at the orbit {aspect_ratio:.4}; Σ at {WAKE_SAMPLES} azimuths; the gas within 2 R_H = {:.2} au of the planet left out\n",
        2.0 * hill
    );
    println!(
        "| snapshot | t (yr) | R (au) | linear wake from the planet (rad) | densest point from the planet (rad) | linear / densest | its contrast | max/mean with the planet's gas (the run's) | circle left out |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    // Per wake radius, each snapshot's densest point (azimuth, contrast), for the summary.
    let mut peaks: Vec<Vec<(f64, f64)>> = vec![Vec::new(); exp.output.wake_radii.len()];
    for path in &args[1..] {
        let snap = repro::snapshot::read(Path::new(path))?;
        if snap.dimensions != 2 {
            bail!(
                "{path}: a {}D snapshot; the wake is measured in 2D",
                snap.dimensions
            );
        }
        let position = snap.positions::<2>();
        let at = planet.position::<2>(units::years_to_code(snap.time_years));
        let planet_azimuth = at[1].atan2(at[0]);
        let name = Path::new(path)
            .file_name()
            .map_or(path.clone(), |s| s.to_string_lossy().into());
        let (phi, circles) = interpolate_on_circles(
            exp.numerics.kernel,
            &position,
            &snap.mass,
            &snap.smoothing_length,
            &exp.output.wake_radii,
            WAKE_SAMPLES,
        );
        for (slot, (&radius, sigma)) in exp.output.wake_radii.iter().zip(&circles).enumerate() {
            let near: Vec<bool> = phi
                .iter()
                .map(|&p| {
                    (Vector::<2>::new(radius * p.cos(), radius * p.sin()) - at).norm() < 2.0 * hill
                })
                .collect();
            let linear = linear_wake_azimuth(radius, orbit, aspect_ratio, 0.0);
            let whole = sigma.iter().copied().fold(0.0, f64::max)
                / (sigma.iter().sum::<f64>() / WAKE_SAMPLES as f64);
            let (peak, ratio, contrast, left_out) =
                match circle_peak(&phi, sigma, &near, planet_azimuth) {
                    Some(p) => {
                        peaks[slot].push((p.azimuth_from_planet, p.contrast));
                        (
                            format!("{:+.3}", p.azimuth_from_planet),
                            format!("{:.2}", linear / p.azimuth_from_planet),
                            format!("{:.2}", p.contrast),
                            format!("{:.0} %", 100.0 * p.excluded),
                        )
                    }
                    None => ("—".into(), "—".into(), "—".into(), "all".into()),
                };
            println!(
                "| {name} | {:.0} | {radius} | {linear:+.3} | {peak} | {ratio} | {contrast} | {whole:.2} | {left_out} |",
                snap.time_years
            );
        }
    }
    summary(&exp.output.wake_radii, &peaks, orbit, aspect_ratio);
    Ok(())
}

/// Over the snapshots, per radius: the median azimuth of the densest point, the linear
/// wake's over it, how many snapshots put the densest point within a factor 2 of that
/// median on its side of the planet (the rest found something else densest), and the
/// densest point's contrast, mean ± standard deviation over the snapshots.
fn summary(radii: &[f64], peaks: &[Vec<(f64, f64)>], orbit: f64, aspect_ratio: f64) {
    println!(
        "\n| R (au) | linear wake (rad) | median densest point (rad) | linear / median | snapshots with the densest point at the median's azimuth (within × 2) | contrast, mean ± sd over the snapshots |"
    );
    println!("|---|---|---|---|---|---|");
    for (&radius, found) in radii.iter().zip(peaks) {
        if found.is_empty() {
            println!("| {radius} | — | — | — | 0 | — |");
            continue;
        }
        let mut azimuths: Vec<f64> = found.iter().map(|p| p.0).collect();
        azimuths.sort_by(f64::total_cmp);
        let median = azimuths[azimuths.len() / 2];
        let on_wake = found
            .iter()
            .filter(|p| p.0 / median >= 0.5 && p.0 / median <= 2.0)
            .count();
        let n = found.len() as f64;
        let mean = found.iter().map(|p| p.1).sum::<f64>() / n;
        let sd = if found.len() > 1 {
            (found.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            f64::NAN
        };
        let linear = linear_wake_azimuth(radius, orbit, aspect_ratio, 0.0);
        println!(
            "| {radius} | {linear:+.3} | {median:+.3} | {:.2} | {on_wake} of {} | {mean:.2} ± {sd:.2} |",
            linear / median,
            found.len()
        );
    }
}

//! Where a planet-disc run spends its particle updates: the Courant step of each particle of
//! a snapshot, split into the sound speed's part and the approaching shear's part.
//!
//! ```text
//! cargo run --release -p repro --example courant_budget -- EXPERIMENT.toml CASE SNAPSHOT.parquet...
//! ```
//!
//! Under the substepped point-mass scheme the SPH step of particle i is, almost always, the
//! Courant step with Phantom's signal speed (`courant_signal = "phantom"`):
//!
//!   dt_i = C_cour h_i / (c_i + β a_i),   a_i = max_j max(0, −v_ij·r̂_ij),
//!
//! so the updates per particle-year, ⟨1/dt⟩, are the sum of a sound part ⟨c/(C_cour h)⟩, which
//! grows as h falls (√N in 2D), and an approach part ⟨β a/(C_cour h)⟩. In Keplerian shear the
//! largest approach speed across the kernel is a fixed multiple of Ω h, so that part does not
//! depend on h at all. The example prints both parts, the ratio a/(Ω h) and h/H, and, for
//! comparison, the updates per particle-year of the engine's own block levels on the same
//! particles (each step rounded down to dt_max/2^l). a_i is taken over the engine's symmetric
//! neighbour list, as the force loop takes it ([`diagnostics::courant`], whose test checks
//! the engine's levels against it).

use anyhow::{Context, bail};
use diagnostics::courant::courant_rates;
use repro::planet_disc::PlanetExperiment;
use sph_core::{Particles, Simulation, Vector, units};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        bail!("usage: courant_budget EXPERIMENT.toml CASE SNAPSHOT.parquet...");
    }
    let file = Path::new(&args[0]);
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = PlanetExperiment::parse(&text, file)?;
    let case = exp
        .cases
        .iter()
        .find(|c| c.label == args[1])
        .with_context(|| format!("{}: no case labelled {}", file.display(), args[1]))?;
    let config = exp.engine_config(case);
    let c =
        units::isothermal_sound_speed(exp.physics.temperature, exp.physics.mean_molecular_weight);
    let (courant, beta) = (config.courant, config.beta);
    let star = exp.disc.star_mass;
    if exp.planet.motion != repro::planet_disc::PlanetMotion::Circular {
        bail!(
            "{}: the planet's position is known here for `motion = \"circular\"` only",
            file.display()
        );
    }
    let planet = exp.point_masses()[1];
    let hill = exp.planet_mass_and_hill_radius().1;
    println!(
        "| snapshot | N | t (yr) | median h/H | median a/(Ω h) | sound part | approach part | ⟨1/dt⟩ | engine levels | {} | updates (particles) within 2 R_H of the planet |",
        zone_names().join(" | ")
    );
    println!(
        "|---|---|---|---|---|---|---|---|---|{}",
        "---|".repeat(ZONES.len() + 2)
    );
    for path in &args[2..] {
        let snap = repro::snapshot::read(Path::new(path))?;
        if snap.dimensions != 2 {
            bail!(
                "{path}: a {}D snapshot; this budget is for the 2D discs",
                snap.dimensions
            );
        }
        let n = snap.mass.len();
        let mut particles = Particles::new(
            snap.positions::<2>(),
            snap.velocities::<2>(),
            snap.mass.clone(),
            snap.smoothing_length[0],
        )?;
        particles.smoothing_length = snap.smoothing_length.clone();
        // No point masses: under the substepped scheme they do not enter the SPH step, and
        // the planet's phase at the snapshot's time is not the one a new run would start at.
        let sim = Simulation::new(
            particles,
            Vec::new(),
            config.clone(),
            case.switch.build::<2>(case.alpha)?,
        )?;
        let p = sim.switch_context().particles;
        let neighbours = sim.neighbour_lists();
        let dt_max_years = units::code_to_years(config.dt_max);
        // Rates are per code time unit; this many of them make a year.
        let code_year = units::years_to_code(1.0);
        let mut sound = 0.0;
        let mut approach_part = 0.0;
        let mut levels = 0.0;
        let mut by_zone = [0.0; ZONES.len() + 1];
        let planet_at = planet.position::<2>(units::years_to_code(snap.time_years));
        let (mut near_planet, mut near_planet_count) = (0.0, 0usize);
        let mut h_over_scale_height = Vec::with_capacity(n);
        let mut approach_over_shear = Vec::with_capacity(n);
        let budget = courant_rates(
            &p.position,
            &p.velocity,
            &p.smoothing_length,
            neighbours,
            &p.sound_speed,
            beta,
            courant,
        );
        for (i, r) in budget.iter().enumerate() {
            let x = p.position[i];
            let a = r.approach_speed;
            let h = p.smoothing_length[i];
            let radius = x.norm();
            let omega = (units::G * star / radius.powi(3)).sqrt();
            sound += r.sound_rate * code_year;
            approach_part += r.approach_rate * code_year;
            let rate = f64::from(1u32 << sim.levels()[i]) / dt_max_years;
            levels += rate;
            by_zone[ZONES.iter().take_while(|&&edge| radius >= edge).count()] += rate;
            if (x - planet_at).norm() < 2.0 * hill {
                near_planet += rate;
                near_planet_count += 1;
            }
            h_over_scale_height.push(h * omega / c);
            approach_over_shear.push(a / (omega * h));
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let nf = n as f64;
        let counts = zone_counts(&p.position);
        let shares: Vec<String> = by_zone
            .iter()
            .zip(&counts)
            .map(|(z, &k)| {
                format!(
                    "{:.0} % ({:.0} %)",
                    100.0 * z / levels,
                    100.0 * k as f64 / nf
                )
            })
            .collect();
        println!(
            "| {} | {n} | {:.1} | {:.3} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:.1} % ({near_planet_count}) |",
            Path::new(path)
                .file_name()
                .map_or(path.clone(), |s| s.to_string_lossy().into()),
            snap.time_years,
            median(&mut h_over_scale_height),
            median(&mut approach_over_shear),
            sound / nf,
            approach_part / nf,
            (sound + approach_part) / nf,
            levels / nf,
            shares.join(" | "),
            100.0 * near_planet / levels
        );
    }
    Ok(())
}

/// Radii (au) between the zones of the update shares: inside the disc's initial inner edge,
/// the inner disc, the planet's gap and wakes (1.5 au either side of its orbit), the outer
/// disc.
const ZONES: [f64; 3] = [5.0, 8.5, 11.5];

fn zone_names() -> Vec<String> {
    let mut names = vec![format!("R < {}", ZONES[0])];
    names.extend(ZONES.windows(2).map(|w| format!("{}-{}", w[0], w[1])));
    names.push(format!("R > {}", ZONES[ZONES.len() - 1]));
    names
        .iter()
        .map(|z| format!("updates (particles) at {z} au"))
        .collect()
}

fn zone_counts(position: &[Vector<2>]) -> Vec<usize> {
    let mut counts = vec![0; ZONES.len() + 1];
    for x in position {
        counts[ZONES.iter().take_while(|&&edge| x.norm() >= edge).count()] += 1;
    }
    counts
}

//! Switch values on a Keplerian disc (Sects. 2, 3 and 7; Table 1): the Balsara factor B, the
//! Keplerian indicator NK and the Cullen-Dehnen α_loc measured on the random ring, on the ring
//! after it has settled under pressure and AV, and inside and outside a convergence zone.

use crate::config::{Meta, Numerics, RingSetup, validate_av, validate_gas};
use crate::ic::gaussian_ring;
use crate::validate::{Checker, MAX_DURATION_YEARS};
use diagnostics::dissipation::{DissipationSplit, dissipation_split};
use diagnostics::stats::{Summary, summarise};
use serde::{Deserialize, Serialize};
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::switch::NoSwitch;
use sph_core::{Particles, Simulation, SimulationConfig, Vector, units};
use switches::SwitchConfig;
use switches::balsara::{BalsaraParams, balsara_factor};
use switches::cullen_dehnen::{CullenDehnenParams, local_alpha};
use switches::nk::{Nk, NkParams, Perpendicularity};
use switches::reconstruction::{ReconstructionParams, surviving_fraction};

/// `[settling]`: how the random ring becomes the settled one.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settling {
    pub years: f64,
    pub pressure: bool,
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub alpha: f64,
    pub beta: f64,
    pub switch: SwitchConfig,
    /// Gas closer than this to the star (au) is accreted while settling (0 = never).
    #[serde(default)]
    pub accretion_radius: f64,
}

/// `[zone]`: the convergence zones.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Centre of the zone on the random disc (au).
    pub random_centre: [f64; 2],
    /// Centre of the zone on the settled disc (au).
    pub settled_centre: [f64; 2],
    /// How many neighbours of the central particle converge on it.
    pub members: usize,
    /// Largest convergence speed as a fraction of the central particle's orbital speed.
    pub amplitude: f64,
    /// The second reading: the largest convergence speed in km/s (Sect. 3's "up to
    /// 1.5 km/s"), whatever fraction of the true orbital speed that is.
    pub absolute_speed_kms: f64,
}

/// `[measure]`: the switch parameters the values are computed with.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measure {
    pub balsara: BalsaraParams,
    pub nk: NkParams,
    pub cullen_dehnen: CullenDehnenParams,
    /// The reconstruction whose surviving fraction of AV is measured (ours).
    pub reconstruction: ReconstructionParams,
}

/// `[robustness]`: sweeps the paper only asserts.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robustness {
    pub particles: Vec<usize>,
    pub neighbours: Vec<f64>,
    pub amplitudes: Vec<f64>,
    pub epsilons: Vec<f64>,
}

/// `[scale.ci]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesCi {
    pub particles: Option<usize>,
    pub settle_years: Option<f64>,
    pub robustness_particles: Option<Vec<usize>>,
}

/// `[scale]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesScales {
    pub ci: SwitchValuesCi,
}

/// An experiment of kind `switch_values`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesExperiment {
    pub experiment: Meta,
    pub ring: RingSetup,
    pub settling: Settling,
    pub numerics: Numerics,
    pub zone: Zone,
    pub measure: Measure,
    pub robustness: Robustness,
    #[serde(default)]
    pub scale: SwitchValuesScales,
}

/// Per-particle switch values of one snapshot, under every reading.
#[derive(Debug, Clone)]
pub struct SwitchValues {
    pub balsara: Vec<f64>,
    pub balsara_zero_where_diverging: Vec<f64>,
    pub nk: Vec<f64>,
    pub nk_absolute: Vec<f64>,
    pub cd_alpha_loc: Vec<f64>,
    /// The fraction of AV that survives reconstruction (ours).
    pub rec_fraction: Vec<f64>,
}

/// Summaries of one region of one snapshot.
#[derive(Debug, Clone)]
pub struct RegionSummary {
    pub disc: String,
    pub region: String,
    pub count: usize,
    pub balsara: Summary,
    pub balsara_zero_where_diverging: Summary,
    pub nk: Summary,
    pub nk_absolute: Summary,
    pub cd_alpha_loc: Summary,
    pub rec_fraction: Summary,
}

/// The engine configuration used to measure a snapshot: only h, ρ and the gradients matter.
fn measuring_config(exp: &SwitchValuesExperiment, neighbours: f64) -> SimulationConfig {
    SimulationConfig {
        kernel: exp.numerics.kernel,
        neighbours,
        pressure: false,
        sound_speed: SoundSpeed::isothermal(
            exp.settling.temperature,
            exp.settling.mean_molecular_weight,
        ),
        alpha: 0.0,
        beta: 0.0,
        dt_max: units::years_to_code(exp.numerics.sample_interval_years),
        max_levels: exp.numerics.max_levels,
        stepping: exp.numerics.stepping,
        h_tolerance: exp.numerics.h_tolerance,
        ..Default::default()
    }
}

/// The central particle nearest `point` and its `members` nearest neighbours.
pub fn zone_members(
    position: &[Vector<2>],
    point: [f64; 2],
    members: usize,
) -> (usize, Vec<usize>) {
    let p = Vector::<2>::new(point[0], point[1]);
    let centre = (0..position.len())
        .min_by(|&a, &b| {
            (position[a] - p)
                .norm()
                .total_cmp(&(position[b] - p).norm())
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let xc = position[centre];
    let mut others: Vec<usize> = (0..position.len()).filter(|&j| j != centre).collect();
    others.sort_by(|&a, &b| {
        (position[a] - xc)
            .norm()
            .total_cmp(&(position[b] - xc).norm())
            .then(a.cmp(&b))
    });
    others.truncate(members);
    (centre, others)
}

/// Adds the convergence of Sect. 7: each member j gets −A |v_c| (r_j − r_c)/d_max, pointing
/// at the central particle c and proportional to its distance, the largest A |v_c|.
pub fn add_convergence(
    position: &[Vector<2>],
    velocity: &mut [Vector<2>],
    centre: usize,
    members: &[usize],
    amplitude: f64,
) {
    let xc = position[centre];
    let speed = velocity[centre].norm();
    let d_max = members
        .iter()
        .map(|&j| (position[j] - xc).norm())
        .fold(0.0, f64::max);
    for &j in members {
        velocity[j] -= (position[j] - xc) * (amplitude * speed / d_max);
    }
}

/// The snapshot (positions, velocities, masses) with its h, ρ and gradients computed, as
/// the switch values are measured on it.
fn measuring_simulation(
    exp: &SwitchValuesExperiment,
    neighbours: f64,
    position: Vec<Vector<2>>,
    velocity: Vec<Vector<2>>,
    mass: Vec<f64>,
    h_guess: f64,
) -> anyhow::Result<Simulation<2>> {
    let p = Particles::new(position, velocity, mass, h_guess)?;
    let mut sim = Simulation::new(
        p,
        vec![PointMass::star(exp.ring.star_mass)],
        measuring_config(exp, neighbours),
        Box::new(NoSwitch),
    )?;
    // A second pass so that the acceleration gradients (Cullen-Dehnen's d(∇·v)/dt) use the
    // snapshot's own accelerations.
    sim.refresh()?;
    Ok(sim)
}

/// The particle snapshot of a ring (positions, velocities, masses) with the h and ρ the
/// switch values are measured with.
pub fn ring_snapshot(
    exp: &SwitchValuesExperiment,
    snap: &(Vec<Vector<2>>, Vec<Vector<2>>, Vec<f64>),
) -> anyhow::Result<crate::snapshot::ParticleSnapshot> {
    let (pos, vel, mass) = snap;
    let nb = exp.numerics.neighbours;
    let h0 = crate::ic::ring_initial_h(&exp.ring, nb, mass[0]);
    let sim = measuring_simulation(exp, nb, pos.clone(), vel.clone(), mass.clone(), h0)?;
    Ok(crate::snapshot::ParticleSnapshot::of(&sim))
}

/// Measures every switch on the snapshot (positions, velocities, masses).
pub fn measure(
    exp: &SwitchValuesExperiment,
    neighbours: f64,
    position: Vec<Vector<2>>,
    velocity: Vec<Vector<2>>,
    mass: Vec<f64>,
    h_guess: f64,
) -> anyhow::Result<SwitchValues> {
    let sim = measuring_simulation(exp, neighbours, position, velocity, mass, h_guess)?;
    let ctx = sim.switch_context();
    let p = ctx.particles;
    let n = p.len();
    let m = &exp.measure;
    let zero_div = BalsaraParams {
        zero_where_diverging: true,
        ..m.balsara
    };
    let nk_as_written = Nk::new(NkParams {
        perpendicularity: Perpendicularity::AsWritten,
        ..m.nk
    });
    let nk_absolute = Nk::new(NkParams {
        perpendicularity: Perpendicularity::Absolute,
        ..m.nk
    });
    let nk_of = |nk: &Nk, i: usize| nk.particle_indicator(&ctx, i);
    let b = |prm: &BalsaraParams, i: usize| {
        balsara_factor(
            &p.velocity_gradient[i],
            p.sound_speed[i],
            p.smoothing_length[i],
            prm,
        )
    };
    Ok(SwitchValues {
        balsara: (0..n).map(|i| b(&m.balsara, i)).collect(),
        balsara_zero_where_diverging: (0..n).map(|i| b(&zero_div, i)).collect(),
        nk: (0..n).map(|i| nk_of(&nk_as_written, i)).collect(),
        nk_absolute: (0..n).map(|i| nk_of(&nk_absolute, i)).collect(),
        cd_alpha_loc: (0..n)
            .map(|i| local_alpha(&ctx, i, &m.cullen_dehnen).0)
            .collect(),
        rec_fraction: (0..n)
            .map(|i| surviving_fraction(&ctx, i, &m.reconstruction))
            .collect(),
    })
}

/// Summaries inside (`conv`) and outside (`disk`) a zone; with no zone, `disk` is everything.
pub fn summarise_regions(disc: &str, values: &SwitchValues, inside: &[bool]) -> Vec<RegionSummary> {
    let pick = |v: &[f64], want: bool| -> Vec<f64> {
        v.iter()
            .zip(inside)
            .filter(|(_, z)| **z == want)
            .map(|(&x, _)| x)
            .collect()
    };
    let mut out = Vec::new();
    for (region, want) in [("disk", false), ("conv", true)] {
        let count = inside.iter().filter(|&&z| z == want).count();
        if count == 0 {
            continue;
        }
        let s = |v: &[f64]| summarise(&pick(v, want), 0.3, 0.6);
        out.push(RegionSummary {
            disc: disc.to_owned(),
            region: region.to_owned(),
            count,
            balsara: s(&values.balsara),
            balsara_zero_where_diverging: s(&values.balsara_zero_where_diverging),
            nk: s(&values.nk),
            nk_absolute: s(&values.nk_absolute),
            cd_alpha_loc: s(&values.cd_alpha_loc),
            rec_fraction: s(&values.rec_fraction),
        });
    }
    out
}

/// One row of a robustness sweep.
#[derive(Debug, Clone)]
pub struct RobustRow {
    pub sweep: String,
    pub disc: String,
    pub value: f64,
    pub b_disk: f64,
    pub b_conv: f64,
    pub nk_disk: f64,
    pub nk_conv: f64,
    pub nk_absolute_conv: f64,
    pub cd_disk: f64,
    pub cd_conv: f64,
}

/// Everything the experiment measured.
pub struct SwitchValuesResult {
    pub regions: Vec<RegionSummary>,
    pub robustness: Vec<RobustRow>,
    pub settle_wall_seconds: f64,
    /// Particles the star accreted while the ring settled.
    pub settle_accreted: usize,
    /// The AV dissipation of the settling ring by term, summed over its samples.
    pub settle_dissipation: DissipationSplit,
    /// The random and the settled ring (written as `snapshots/<name>.parquet`).
    pub snapshots: Vec<(String, crate::snapshot::ParticleSnapshot)>,
}

type Snapshot = (Vec<Vector<2>>, Vec<Vector<2>>, Vec<f64>);

/// Measures a snapshot with a convergence zone about `centre` (or none), returning values and
/// the inside mask.
fn measure_with_zone(
    exp: &SwitchValuesExperiment,
    neighbours: f64,
    snap: &Snapshot,
    zone: Option<([f64; 2], f64)>,
) -> anyhow::Result<(SwitchValues, Vec<bool>)> {
    let (pos, vel, mass) = snap;
    let mut vel = vel.clone();
    let mut inside = vec![false; pos.len()];
    if let Some((point, amplitude)) = zone {
        let (c, members) = zone_members(pos, point, exp.zone.members);
        add_convergence(pos, &mut vel, c, &members, amplitude);
        inside[c] = true;
        for &j in &members {
            inside[j] = true;
        }
    }
    let h0 = crate::ic::ring_initial_h(&exp.ring, neighbours, mass[0]);
    let values = measure(exp, neighbours, pos.clone(), vel, mass.clone(), h0)?;
    Ok((values, inside))
}

fn mean_where(v: &[f64], inside: &[bool], want: bool) -> f64 {
    let sel: Vec<f64> = v
        .iter()
        .zip(inside)
        .filter(|(_, z)| **z == want)
        .map(|(&x, _)| x)
        .collect();
    if sel.is_empty() {
        f64::NAN
    } else {
        sel.iter().sum::<f64>() / sel.len() as f64
    }
}

fn robust_row(sweep: &str, disc: &str, value: f64, v: &SwitchValues, inside: &[bool]) -> RobustRow {
    RobustRow {
        sweep: sweep.to_owned(),
        disc: disc.to_owned(),
        value,
        b_disk: mean_where(&v.balsara, inside, false),
        b_conv: mean_where(&v.balsara, inside, true),
        nk_disk: mean_where(&v.nk, inside, false),
        nk_conv: mean_where(&v.nk, inside, true),
        nk_absolute_conv: mean_where(&v.nk_absolute, inside, true),
        cd_disk: mean_where(&v.cd_alpha_loc, inside, false),
        cd_conv: mean_where(&v.cd_alpha_loc, inside, true),
    }
}

/// Evolves the random ring with pressure and AV (the paper: controlled by B) to settle it;
/// returns the settled ring, the particles accreted and the AV dissipation by term summed
/// over the samples.
pub fn settle(
    exp: &SwitchValuesExperiment,
    snap: &Snapshot,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(Snapshot, usize, DissipationSplit)> {
    let (pos, vel, mass) = snap.clone();
    let s = &exp.settling;
    let n = &exp.numerics;
    let p = Particles::new(
        pos,
        vel,
        mass.clone(),
        crate::ic::ring_initial_h(&exp.ring, n.neighbours, mass[0]),
    )?;
    let cfg = n.engine_config(
        s.pressure,
        sph_core::eos::SoundSpeed::isothermal(s.temperature, s.mean_molecular_weight),
        s.alpha,
        s.beta,
        false,
    );
    let mut sim = Simulation::new(
        p,
        vec![PointMass::star(exp.ring.star_mass).with_accretion_radius(s.accretion_radius)],
        cfg,
        s.switch.build::<2>(s.alpha)?,
    )?;
    let blocks = (s.years / n.sample_interval_years).round() as usize;
    let mut dissipation = DissipationSplit::default();
    for k in 1..=blocks {
        crate::runner::stop_point(|| {
            format!(
                "the ring's settling run stopped at t = {} yr; nothing was written (this kind has no checkpoints: rerun to start again)",
                (k - 1) as f64 * n.sample_interval_years
            )
        })?;
        sim.advance_block()?;
        let heating = sim.viscous_heating();
        dissipation = dissipation.plus(&dissipation_split(&sim.particles.mass, &heating, |_| true));
        bar.set_position((k as f64 * n.sample_interval_years) as u64);
    }
    bar.finish();
    let accreted = sim.accreted()[0].particles;
    let p = sim.particles;
    Ok(((p.position, p.velocity, p.mass), accreted, dissipation))
}

/// Runs the whole experiment.
pub fn run(
    exp: &SwitchValuesExperiment,
    seed: u64,
    progress: &crate::runner::Progress,
) -> anyhow::Result<SwitchValuesResult> {
    let nb = exp.numerics.neighbours;
    let base = exp.zone.amplitude;
    let random = gaussian_ring(&exp.ring, seed);
    let mut regions = Vec::new();
    let (v, inside) = measure_with_zone(exp, nb, &random, None)?;
    regions.extend(summarise_regions("random", &v, &inside));
    let (v, inside) = measure_with_zone(exp, nb, &random, Some((exp.zone.random_centre, base)))?;
    regions.extend(summarise_regions("random+zone", &v, &inside));
    let absolute = |snap: &Snapshot, point: [f64; 2]| {
        let (c, _) = zone_members(&snap.0, point, exp.zone.members);
        units::kms_to_code(exp.zone.absolute_speed_kms) / snap.1[c].norm()
    };
    let a_random = absolute(&random, exp.zone.random_centre);
    let (v, inside) =
        measure_with_zone(exp, nb, &random, Some((exp.zone.random_centre, a_random)))?;
    regions.extend(summarise_regions(
        &format!("random+zone {} km/s", exp.zone.absolute_speed_kms),
        &v,
        &inside,
    ));
    let start = std::time::Instant::now();
    let bar = progress.bar("settling", exp.settling.years.round() as u64);
    let (settled, settle_accreted, settle_dissipation) = settle(exp, &random, &bar)?;
    let settle_wall_seconds = start.elapsed().as_secs_f64();
    let (v, inside) = measure_with_zone(exp, nb, &settled, None)?;
    regions.extend(summarise_regions("settled", &v, &inside));
    let (v, inside) = measure_with_zone(exp, nb, &settled, Some((exp.zone.settled_centre, base)))?;
    regions.extend(summarise_regions("settled+zone", &v, &inside));
    let a_settled = absolute(&settled, exp.zone.settled_centre);
    let (v, inside) = measure_with_zone(
        exp,
        nb,
        &settled,
        Some((exp.zone.settled_centre, a_settled)),
    )?;
    regions.extend(summarise_regions(
        &format!("settled+zone {} km/s", exp.zone.absolute_speed_kms),
        &v,
        &inside,
    ));

    let r = &exp.robustness;
    let mut robustness = Vec::new();
    for &np in &r.particles {
        let ring = RingSetup {
            particles: np,
            ..exp.ring.clone()
        };
        let snap = gaussian_ring(&ring, seed);
        let e = SwitchValuesExperiment {
            ring,
            ..exp.clone()
        };
        let (v, inside) = measure_with_zone(&e, nb, &snap, None)?;
        robustness.push(robust_row("particles", "random", np as f64, &v, &inside));
    }
    for &k in &r.neighbours {
        let (v, inside) = measure_with_zone(exp, k, &random, None)?;
        robustness.push(robust_row("neighbours", "random", k, &v, &inside));
    }
    for (disc, snap, centre) in [
        ("random", &random, exp.zone.random_centre),
        ("settled", &settled, exp.zone.settled_centre),
    ] {
        for &a in &r.amplitudes {
            let (v, inside) = measure_with_zone(exp, nb, snap, Some((centre, a)))?;
            robustness.push(robust_row("amplitude", disc, a, &v, &inside));
        }
        for &eps in &r.epsilons {
            let mut e = exp.clone();
            e.measure.nk.epsilon = eps;
            let (v, inside) = measure_with_zone(&e, nb, snap, Some((centre, base)))?;
            robustness.push(robust_row("epsilon", disc, eps, &v, &inside));
        }
    }
    let snapshots = vec![
        ("random".to_owned(), ring_snapshot(exp, &random)?),
        ("settled".to_owned(), ring_snapshot(exp, &settled)?),
    ];
    Ok(SwitchValuesResult {
        regions,
        robustness,
        settle_wall_seconds,
        settle_accreted,
        settle_dissipation,
        snapshots,
    })
}

impl SwitchValuesExperiment {
    /// Checks values against their allowed ranges.
    pub fn check(&self, c: &Checker) -> Result<(), crate::ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        let r = &self.ring;
        r.validate(c)?;
        let s = &self.settling;
        c.real(
            "settling.years",
            s.years,
            (0.0..=MAX_DURATION_YEARS).contains(&s.years),
            &format!("[0, {MAX_DURATION_YEARS}]"),
        )?;
        validate_gas(c, "settling", s.temperature, s.mean_molecular_weight)?;
        validate_av(c, "settling.alpha", s.alpha, "settling.beta", s.beta)?;
        c.switch("settling.switch", &s.switch)?;
        let inner_edge = r.radius - r.width * r.truncation;
        c.real(
            "settling.accretion_radius",
            s.accretion_radius,
            s.accretion_radius >= 0.0 && s.accretion_radius < inner_edge,
            &format!("[0, {inner_edge}) au (inside the ring's inner edge)"),
        )?;
        let settle_span = if s.years > 0.0 {
            s.years
        } else {
            MAX_DURATION_YEARS
        };
        self.numerics.validate(c, settle_span)?;
        let z = &self.zone;
        let far = 1e5;
        c.each(
            "zone.random_centre",
            &z.random_centre,
            |x| x.abs() <= far,
            "each in [-1e5, 1e5] au",
        )?;
        c.each(
            "zone.settled_centre",
            &z.settled_centre,
            |x| x.abs() <= far,
            "each in [-1e5, 1e5] au",
        )?;
        c.real(
            "zone.absolute_speed_kms",
            z.absolute_speed_kms,
            z.absolute_speed_kms > 0.0 && z.absolute_speed_kms < 100.0,
            "(0, 100)",
        )?;
        c.real(
            "zone.amplitude",
            z.amplitude,
            z.amplitude > 0.0 && z.amplitude < 1.0,
            "(0, 1)",
        )?;
        let fewest = self
            .robustness
            .particles
            .iter()
            .copied()
            .chain([r.particles])
            .min()
            .unwrap_or(r.particles);
        c.count(
            "zone.members",
            z.members,
            1,
            fewest.saturating_sub(1).max(1),
        )?;
        c.switch("measure.nk", &SwitchConfig::Nk(self.measure.nk))?;
        c.switch(
            "measure.cullen_dehnen",
            &SwitchConfig::CullenDehnen(self.measure.cullen_dehnen),
        )?;
        c.switch(
            "measure.reconstruction",
            &SwitchConfig::Reconstruction(self.measure.reconstruction),
        )?;
        let rb = &self.robustness;
        for (i, &n) in rb.particles.iter().enumerate() {
            c.particles(&format!("robustness.particles[{i}]"), n)?;
        }
        c.each(
            "robustness.neighbours",
            &rb.neighbours,
            |n| (2.0..=1000.0).contains(&n),
            "each in [2, 1000]",
        )?;
        c.each(
            "robustness.amplitudes",
            &rb.amplitudes,
            |a| a > 0.0 && a < 1.0,
            "each in (0, 1)",
        )?;
        c.each(
            "robustness.epsilons",
            &rb.epsilons,
            |e| e > 0.0 && e < 1.0,
            "each in (0, 1)",
        )?;
        for (key, len) in [
            ("robustness.particles (length)", rb.particles.len()),
            ("robustness.neighbours (length)", rb.neighbours.len()),
            ("robustness.amplitudes (length)", rb.amplitudes.len()),
            ("robustness.epsilons (length)", rb.epsilons.len()),
        ] {
            c.count(key, len, 0, 100)?;
        }
        let ci = &self.scale.ci;
        if let Some(n) = ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(y) = ci.settle_years {
            c.real(
                "scale.ci.settle_years",
                y,
                (0.0..=MAX_DURATION_YEARS).contains(&y),
                &format!("[0, {MAX_DURATION_YEARS}]"),
            )?;
        }
        if let Some(list) = &ci.robustness_particles {
            for (i, &n) in list.iter().enumerate() {
                c.particles(&format!("scale.ci.robustness_particles[{i}]"), n)?;
            }
            c.count("scale.ci.robustness_particles (length)", list.len(), 0, 100)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: crate::Scale) -> Self {
        let mut e = self.clone();
        if scale == crate::Scale::Ci {
            let ci = &self.scale.ci;
            if let Some(n) = ci.particles {
                e.ring.particles = n;
            }
            if let Some(t) = ci.settle_years {
                e.settling.years = t;
            }
            if let Some(list) = &ci.robustness_particles {
                e.robustness.particles = list.clone();
            }
        }
        e
    }
}

/// Reads and validates a `switch_values` experiment, at the paper's scale and at the CI scale.
pub fn parse(
    text: &str,
    file: &std::path::Path,
) -> Result<SwitchValuesExperiment, crate::ConfigError> {
    crate::validate::parse_validated(text, file)
}

impl crate::validate::Validate for SwitchValuesExperiment {
    fn validate(&self, c: &Checker) -> Result<(), crate::ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(crate::Scale::Ci)
    }
}

fn summary_columns(rows: &[RegionSummary]) -> Vec<polars::prelude::Column> {
    use polars::prelude::*;
    let mut cols = vec![
        Column::new(
            "disc".into(),
            rows.iter().map(|r| r.disc.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "region".into(),
            rows.iter().map(|r| r.region.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "count".into(),
            rows.iter().map(|r| r.count as u64).collect::<Vec<_>>(),
        ),
    ];
    type Pick = fn(&RegionSummary) -> Summary;
    let quantities: [(&str, Pick); 6] = [
        ("b", |r| r.balsara),
        ("b_zero_where_diverging", |r| r.balsara_zero_where_diverging),
        ("nk", |r| r.nk),
        ("nk_absolute", |r| r.nk_absolute),
        ("cd_alpha_loc", |r| r.cd_alpha_loc),
        ("rec_fraction", |r| r.rec_fraction),
    ];
    for (name, pick) in quantities {
        cols.push(Column::new(
            format!("{name}_mean").into(),
            rows.iter().map(|r| pick(r).mean).collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_median").into(),
            rows.iter().map(|r| pick(r).median).collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_frac_above_0.3").into(),
            rows.iter()
                .map(|r| pick(r).fraction_above_low)
                .collect::<Vec<_>>(),
        ));
        cols.push(Column::new(
            format!("{name}_frac_above_0.6").into(),
            rows.iter()
                .map(|r| pick(r).fraction_above_high)
                .collect::<Vec<_>>(),
        ));
    }
    cols
}

fn robustness_frame(
    rows: &[RobustRow],
) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
    use polars::prelude::*;
    let f = |name: &str, g: fn(&RobustRow) -> f64| {
        Column::new(name.into(), rows.iter().map(g).collect::<Vec<_>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "sweep".into(),
            rows.iter().map(|r| r.sweep.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "disc".into(),
            rows.iter().map(|r| r.disc.clone()).collect::<Vec<_>>(),
        ),
        f("value", |r| r.value),
        f("b_disk", |r| r.b_disk),
        f("b_conv", |r| r.b_conv),
        f("nk_disk", |r| r.nk_disk),
        f("nk_conv", |r| r.nk_conv),
        f("nk_absolute_conv", |r| r.nk_absolute_conv),
        f("cd_disk", |r| r.cd_disk),
        f("cd_conv", |r| r.cd_conv),
    ])
}

/// The markdown of Table 1 and the sweeps.
pub fn markdown(
    exp: &SwitchValuesExperiment,
    res: &SwitchValuesResult,
    scale: crate::Scale,
) -> String {
    let mut s = format!(
        "# Table 1: switch values on a Keplerian ring ({} particles, settled for {} yr, scale `{}`)\n\n",
        exp.ring.particles,
        exp.settling.years,
        if scale == crate::Scale::Ci {
            "ci"
        } else {
            "paper"
        }
    );
    s.push_str(&format!(
        "While settling, the star accreted {} particles (accretion radius {} au).\n\n",
        res.settle_accreted, exp.settling.accretion_radius
    ));
    let d = &res.settle_dissipation;
    s.push_str(&format!(
        "Which AV term did the work while the ring settled (summed over its samples): the quadratic term β μ² gave {:.1} % of the AV dissipation, the linear term α c̄ μ the rest; with β μ² at full strength on the same pairs (the switch on the linear term only) the dissipation would be {:.2} times as large.\n\n",
        100.0 * d.quadratic_share(),
        d.unswitched_over_switched()
    ));
    s.push_str("Mean over the particles outside (`disk`) and inside (`conv`) the convergence zone; the paper's value in brackets where it has one. Rec surviving: the fraction of the approach speeds in μ_ij that slope-limited reconstruction leaves (1: the standard AV; the time-dependent methods TDV, SPHENIX and G2 integrate α in time and have no snapshot value: their run means are in Tables 2 and 3).\n\n");
    s.push_str("| disc | region | N | B (paper) | B, 0 where ∇·v>0 | NK as printed (paper) | NK, abs | CD10 α_loc (ours) | Rec surviving (ours) | median B | median NK | B>0.3 | B>0.6 | NK>0.3 | NK>0.6 |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &res.regions {
        let disc_key = if r.disc.starts_with("random") {
            "random"
        } else {
            "settled"
        };
        // The paper's settled disc "conv" column is the zone of Sect. 7 (our settled+zone).
        let paper = |q: &str| {
            let applies = (r.region == "disk" && (r.disc == "random" || r.disc == "settled"))
                || (r.disc == "settled+zone" && r.region == "conv");
            if applies {
                crate::paper::table1_value(disc_key, &r.region, q)
                    .map(|v| format!(" ({v})"))
                    .unwrap_or_default()
            } else {
                String::new()
            }
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.3}{} | {:.3} | {:.3}{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.disc,
            r.region,
            r.count,
            r.balsara.mean,
            paper("B"),
            r.balsara_zero_where_diverging.mean,
            r.nk.mean,
            paper("NK"),
            r.nk_absolute.mean,
            r.cd_alpha_loc.mean,
            r.rec_fraction.mean,
            r.balsara.median,
            r.nk.median,
            r.balsara.fraction_above_low,
            r.balsara.fraction_above_high,
            r.nk.fraction_above_low,
            r.nk.fraction_above_high,
        ));
    }
    s.push_str("\n## Robustness (the paper asserts these; ours)\n\n| sweep | disc | value | B disk | B conv | NK disk | NK conv | NK abs conv | CD10 disk | CD10 conv |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &res.robustness {
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.sweep,
            r.disc,
            r.value,
            r.b_disk,
            r.b_conv,
            r.nk_disk,
            r.nk_conv,
            r.nk_absolute_conv,
            r.cd_disk,
            r.cd_conv
        ));
    }
    s.push_str("\nNaN: no particle in that region (no zone). Sweeps: `particles` and `neighbours` on the random disc without a zone; `amplitude` (fraction of the orbital speed) and `epsilon` (NK's ε) with a zone.\n");
    s
}

/// Runs a `switch_values` experiment file and writes its outputs.
pub fn repro(
    file: &std::path::Path,
    root: &std::path::Path,
    opts: &crate::runner::RunOptions,
) -> anyhow::Result<(String, SwitchValuesResult)> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = parse(&text, file)?.at_scale(opts.scale);
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let progress = crate::runner::Progress::new(opts.progress);
    let start = std::time::Instant::now();
    let (res, threads) = crate::runner::with_threads(opts.threads, || {
        (run(&exp, seed, &progress), rayon::current_num_threads())
    })?;
    let res = res?;
    let total = start.elapsed().as_secs_f64();
    let mut frame = polars::prelude::DataFrame::new_infer_height(summary_columns(&res.regions))?;
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    let mut rob = robustness_frame(&res.robustness)?;
    crate::report::write_frame(&mut rob, &out, "robustness")?;
    for (name, snap) in &res.snapshots {
        snap.write(&out.join("snapshots").join(format!("{name}.parquet")))?;
    }
    let md = markdown(&exp, &res, opts.scale);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let record = toml::toml! {
        experiment = (exp.experiment.name.clone())
        seed = (seed as i64)
        threads = (threads as i64)
        git_commit = (crate::runner::git_commit())
        scale = (crate::merge::scale_name(opts.scale))
        total_wall_seconds = total
        settle_wall_seconds = (res.settle_wall_seconds)
        settle_accreted_particles = (res.settle_accreted as i64)
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok((md, res))
}

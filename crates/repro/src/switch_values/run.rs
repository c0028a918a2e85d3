//! The experiment's evolution and sweeps: the random ring settled under pressure and AV,
//! each snapshot measured with and without a zone, and the robustness sweeps.

use super::{
    RegionSummary, SwitchValues, SwitchValuesExperiment, add_convergence, measure, ring_snapshot,
    summarise_regions, zone_members,
};
use crate::config::RingSetup;
use crate::ic::gaussian_ring;
use diagnostics::dissipation::{DissipationSplit, dissipation_split};
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, Vector, units};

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

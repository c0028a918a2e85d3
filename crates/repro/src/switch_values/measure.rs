//! What each switch reads on one snapshot: B, NK, Cullen-Dehnen's α_loc and the surviving
//! fraction of reconstruction per particle, a convergence zone added to the velocity field,
//! and summaries by region.

use super::SwitchValuesExperiment;
use diagnostics::stats::{Summary, summarise};
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::switch::NoSwitch;
use sph_core::{Particles, Simulation, SimulationConfig, Vector, units};
use switches::balsara::{BalsaraParams, balsara_factor};
use switches::cullen_dehnen::local_alpha;
use switches::nk::{Nk, NkParams, Perpendicularity};
use switches::reconstruction::surviving_fraction;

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

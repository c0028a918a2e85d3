//! `cargo xtask bench`: full engine steps (tree, density and h, gradients, switch, forces,
//! kick-drift) on two discs, reporting particle updates and neighbour interactions per second.

use repro::config::RingSetup;
use repro::ic::gaussian_ring;
use repro::rng::Rng;
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, TimeStepping, Vector, units};
use std::time::Instant;

/// Where the point masses' pull is integrated (`sph_core::PointMassForces`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Forces {
    InStep,
    Substepped,
}

impl From<Forces> for sph_core::PointMassForces {
    fn from(f: Forces) -> Self {
        match f {
            Forces::InStep => Self::InStep,
            Forces::Substepped => Self::Substepped,
        }
    }
}

/// The Courant condition's signal speed (`sph_core::CourantSignal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Signal {
    Monaghan,
    Phantom,
}

impl From<Signal> for sph_core::CourantSignal {
    fn from(s: Signal) -> Self {
        match s {
            Signal::Monaghan => Self::Monaghan,
            Signal::Phantom => Self::Phantom,
        }
    }
}

/// The step scheme every case runs with.
#[derive(Debug, Clone, Copy)]
pub struct Scheme {
    pub forces: sph_core::PointMassForces,
    pub signal: sph_core::CourantSignal,
}

impl Scheme {
    /// `cfg` with this scheme.
    fn apply(&self, cfg: SimulationConfig) -> SimulationConfig {
        SimulationConfig {
            point_mass_forces: self.forces,
            courant_signal: self.signal,
            ..cfg
        }
    }

    fn label(&self) -> String {
        format!(
            "point-mass forces {:?}, Courant signal {:?}",
            self.forces, self.signal
        )
    }
}

/// How a case runs.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Fewer particles and steps.
    pub quick: bool,
    /// Compare our tree with kiddo's first.
    pub compare: bool,
    pub scheme: Scheme,
}

/// One timed run of a bench case.
struct Timing {
    wall: f64,
    /// Simulated years.
    years: f64,
    updates_per_second: f64,
    interactions_per_second: f64,
    digest: u64,
}

fn report<const D: usize>(
    name: &str,
    sim: &mut Simulation<D>,
    blocks: usize,
) -> anyhow::Result<Timing> {
    let before = sim.stats();
    let start = Instant::now();
    for _ in 0..blocks {
        sim.advance_block()?;
    }
    let wall = start.elapsed().as_secs_f64();
    let after = sim.stats();
    let updates = (after.particle_updates - before.particle_updates) as f64;
    let inter = (after.interactions - before.interactions) as f64;
    let n = sim.particles.len();
    let mean_neigh = sim
        .particles
        .neighbour_count
        .iter()
        .map(|&c| c as f64)
        .sum::<f64>()
        / n as f64;
    let substeps = (after.substeps - before.substeps) as f64;
    let years = units::code_to_years(blocks as f64 * sim.config().dt_max);
    let pm_substeps = after.point_mass_substeps - before.point_mass_substeps;
    println!(
        "{name}: time to solution {:.3} s per simulated year ({years} yr in {wall:.2} s)",
        wall / years
    );
    println!(
        "    N = {n}, D = {D}, neighbours ≈ {mean_neigh:.1}, threads = {}, substeps = {}, particle updates = {updates:.0}, point-mass substeps = {pm_substeps}",
        rayon::current_num_threads(),
        after.substeps - before.substeps
    );
    println!(
        "    {:.3e} particle updates/s, {:.3e} neighbour interactions/s (force-loop pairs; density and gradient loops visit as many again)",
        updates / wall,
        inter / wall
    );
    println!(
        "    mean active fraction {:.4}, {:.4e} updates per particle per year",
        updates / (substeps * n as f64),
        updates / (n as f64 * years),
    );
    let ph = after.phase_seconds;
    println!(
        "    time (s): drift+predict {:.3}, tree {:.3}, density+h {:.3}, neighbour lists {:.3}, gradients {:.3}, switch {:.3}, forces+kick {:.3}",
        ph.drift_and_predict - before.phase_seconds.drift_and_predict,
        ph.tree - before.phase_seconds.tree,
        ph.density - before.phase_seconds.density,
        ph.neighbour_lists - before.phase_seconds.neighbour_lists,
        ph.gradients - before.phase_seconds.gradients,
        ph.switch - before.phase_seconds.switch,
        ph.forces - before.phase_seconds.forces
    );
    let crit = after.step_criteria.since(&before.step_criteria);
    println!(
        "    steps set by: Courant {:.1} %, acceleration {:.1} %, orbit fraction {:.1} %, dt_max {:.1} %; held shorter by level limits {:.1} % ({} particle steps)",
        100.0 * crit.share(crit.courant),
        100.0 * crit.share(crit.acceleration),
        100.0 * crit.share(crit.orbit_fraction),
        100.0 * crit.share(crit.dt_max),
        100.0 * crit.share(crit.held_by_level_limits),
        crit.steps()
    );
    let digest = sph_core::checkpoint::state_digest(sim);
    println!("    state digest {digest:016x} (equal digests: bit-identical runs)");
    Ok(Timing {
        wall,
        years,
        updates_per_second: updates / wall,
        interactions_per_second: inter / wall,
        digest,
    })
}

/// The run with the median wall time of a case run `timings.len()` times, and the range;
/// an error if the runs' final states differ (the engine would not be deterministic).
fn summarise(name: &str, mut timings: Vec<Timing>) -> anyhow::Result<()> {
    if timings.iter().any(|t| t.digest != timings[0].digest) {
        anyhow::bail!("the runs of the {name} gave different state digests: not deterministic");
    }
    timings.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    let median = &timings[(timings.len() - 1) / 2];
    let (fastest, slowest) = (&timings[0], &timings[timings.len() - 1]);
    println!(
        "{name}, median of {} runs: time to solution {:.3} s per simulated year, {:.3e} particle updates/s, {:.3e} neighbour interactions/s, wall = {:.2} s (runs: {:.3e} to {:.3e} updates/s; same digest)",
        timings.len(),
        median.wall / median.years,
        median.updates_per_second,
        median.interactions_per_second,
        median.wall,
        slowest.updates_per_second,
        fastest.updates_per_second,
    );
    Ok(())
}

/// A switch kind of the experiment files (`sphenix`, ...) with its default parameters.
pub fn switch_of_kind(kind: &str) -> anyhow::Result<switches::SwitchConfig> {
    let text = format!("kind = {kind:?}");
    let switch: switches::SwitchConfig =
        repro::validate::parse(&text, std::path::Path::new("--switch"))
            .map_err(|e| anyhow::anyhow!("--switch {kind}: not a switch kind ({e})"))?;
    switch.validate()?;
    Ok(switch)
}

fn ring_2d(o: Options) -> anyhow::Result<Timing> {
    ring_2d_with(o, None)
}

/// The 2D ring, with `switch` (none if `None`).
fn ring_2d_with(o: Options, switch: Option<&switches::SwitchConfig>) -> anyhow::Result<Timing> {
    let Options {
        quick,
        compare,
        scheme,
    } = o;
    let n = if quick { 10_000 } else { 80_000 };
    let ic = RingSetup {
        particles: n,
        total_mass: 0.1,
        radius: 10.0,
        width: 1.0,
        truncation: 4.0,
        star_mass: 1.0,
    };
    let (pos, vel, mass) = gaussian_ring(&ic, 1);
    let p = Particles::new(pos, vel, mass, 0.1)?;
    let cfg = SimulationConfig {
        neighbours: 50.0,
        pressure: false,
        sound_speed: SoundSpeed::Uniform {
            sound_speed: units::isothermal_sound_speed(10.0, 2.35),
        },
        alpha: 1.0,
        beta: 0.0,
        stepping: TimeStepping::Global,
        dt_max: units::years_to_code(1.0),
        max_levels: 14,
        ..scheme.apply(SimulationConfig::default())
    };
    let av = match switch {
        Some(s) => s.build::<2>(cfg.alpha)?,
        None => Box::new(sph_core::switch::NoSwitch),
    };
    let name = format!(
        "2D ring, global steps, AV on, switch {}, {}",
        switch.map_or("none", |s| s.label()),
        scheme.label()
    );
    let mut sim = Simulation::new(p, vec![PointMass::star(1.0)], cfg, av)?;
    if compare {
        compare_trees("2D ring", &sim);
    }
    report(&name, &mut sim, if quick { 1 } else { 3 })
}

/// A 3D disc about a one-solar-mass star from 5 to 15 au, H/R = 0.05 at 10 au, ρ Gaussian
/// in z with scale height H = c/Ω, particles on circular orbits; block steps.
struct Disc3d {
    name: &'static str,
    /// Σ ∝ R^-1 times (1 − sqrt(R_in/R)) (Phantom's disc setup's smoothed inner edge), or
    /// plain R^-1.
    smoothed_inner_edge: bool,
    /// c ∝ R^-q.
    sound_speed_power: f64,
    /// dt_max as a fraction of the orbit at 10 au; the run lasts 0.2 orbit.
    dt_max_orbits: f64,
    /// The time-step criteria: (C_cour, C_acc, orbit fraction).
    criteria: (f64, f64, f64),
}

fn disc_3d_run(disc: &Disc3d, o: Options) -> anyhow::Result<Timing> {
    let Options {
        quick,
        compare,
        scheme,
    } = o;
    let n = if quick { 10_000 } else { 80_000 };
    let (r_in, r_out) = (5.0, 15.0);
    let mut rng = Rng::new(3);
    let c10 = 0.05 * (1.0_f64 / 10.0).sqrt(); // H/R · v_K at 10 au
    // Mass per dR ∝ Σ R: uniform in R for Σ ∝ 1/R; with the smoothed edge, drawn by
    // rejection against its largest value, at R_out.
    let taper = |r: f64| 1.0 - (r_in / r).sqrt();
    let (mut pos, mut vel) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while pos.len() < n {
        let r = r_in + (r_out - r_in) * rng.uniform();
        if disc.smoothed_inner_edge && rng.uniform() * taper(r_out) > taper(r) {
            continue;
        }
        let phi = 2.0 * std::f64::consts::PI * rng.uniform();
        let omega = r.powf(-1.5);
        let c = c10 * (r / 10.0).powf(-disc.sound_speed_power);
        let z = c / omega * rng.normal();
        let v = (1.0 / r).sqrt();
        pos.push(Vector::<3>::new(r * phi.cos(), r * phi.sin(), z));
        vel.push(Vector::<3>::new(-v * phi.sin(), v * phi.cos(), 0.0));
    }
    let order = sph_core::particles::spatial_order(&pos);
    let pos = order.iter().map(|&k| pos[k]).collect();
    let vel = order.iter().map(|&k| vel[k]).collect();
    let p = Particles::new(pos, vel, vec![1e-3 / n as f64; n], 0.3)?;
    let (courant, acceleration_factor, orbit_fraction) = disc.criteria;
    let cfg = SimulationConfig {
        neighbours: 58.0,
        pressure: true,
        sound_speed: SoundSpeed::PowerLaw {
            sound_speed: c10,
            reference_radius: 10.0,
            power: disc.sound_speed_power,
            radius: sph_core::eos::Radius::Cylindrical,
        },
        alpha: 1.0,
        beta: 2.0,
        stepping: TimeStepping::Block,
        dt_max: disc.dt_max_orbits * units::kepler_period(10.0, 1.0),
        max_levels: 16,
        courant,
        acceleration_factor,
        orbit_fraction,
        ..scheme.apply(SimulationConfig::default())
    };
    let mut sim = Simulation::new(
        p,
        vec![PointMass::star(1.0)],
        cfg,
        Box::new(sph_core::switch::NoSwitch),
    )?;
    if compare {
        compare_trees("3D disc", &sim);
    }
    let blocks = (0.2 / disc.dt_max_orbits).round() as usize;
    report(
        &format!("{}, {}", disc.name, scheme.label()),
        &mut sim,
        blocks,
    )
}

/// Our defaults: C_cour = 0.3 on h over max_j [c_i + c_j − 3 min(0, v_ij·r̂_ij)],
/// C_acc = 0.3, 1/200 of the local orbit.
const OUR_CRITERIA: (f64, f64, f64) = (0.3, 0.3, 1.0 / 200.0);

fn disc_3d(o: Options) -> anyhow::Result<Timing> {
    let disc = Disc3d {
        name: "3D disc, block steps, 0.2 orbit at 10 au",
        smoothed_inner_edge: false,
        sound_speed_power: 0.5,
        dt_max_orbits: 0.2,
        criteria: OUR_CRITERIA,
    };
    disc_3d_run(&disc, o)
}

/// The disc of Phantom's disc setup as `shared/notes/peers.md` ran it (Σ with the smoothed
/// inner edge, c ∝ R^-1/4, dtmax 0.1 orbit at 10 au), with our time-step criteria.
fn disc_3d_phantom(o: Options) -> anyhow::Result<Timing> {
    let disc = Disc3d {
        name: "3D disc as Phantom's setup, our step criteria, 0.2 orbit at 10 au (Phantom: 2 584 040 updates)",
        smoothed_inner_edge: true,
        sound_speed_power: 0.25,
        dt_max_orbits: 0.1,
        criteria: OUR_CRITERIA,
    };
    disc_3d_run(
        &disc,
        Options {
            compare: false,
            ..o
        },
    )
}

/// The same disc with Phantom's criteria as far as ours can express them: its Courant step
/// C_cour h / max(v_sig, c_i) with v_sig ≈ α c_i + β |v_ij·r̂_ij| is 0.3 h/c in a quiet
/// disc, and ours, on a signal speed near 2c there, takes C_cour = 0.6 to match; its force
/// criterion C_force = 0.25; no orbit-fraction criterion (1/2 orbit, never the smallest).
fn disc_3d_phantom_steps(o: Options) -> anyhow::Result<Timing> {
    let disc = Disc3d {
        name: "3D disc as Phantom's setup, Phantom's step criteria (C_cour 0.6 on our v_sig, C_acc 0.25, no orbit fraction), 0.2 orbit",
        smoothed_inner_edge: true,
        sound_speed_power: 0.25,
        dt_max_orbits: 0.1,
        criteria: (0.6, 0.25, 0.5),
    };
    disc_3d_run(
        &disc,
        Options {
            compare: false,
            ..o
        },
    )
}

/// The disc of `experiments/fig5.toml` (its physics and numerics, the B case) at 200 000
/// particles, block steps from its initial state: the regime every disc run lives in,
/// with a few per cent of the particles active in a substep.
fn planet_2d(o: Options) -> anyhow::Result<Timing> {
    let Options { quick, scheme, .. } = o;
    let (_, mut exp, case) = planet_file_and_case_b("fig5")?;
    exp.disc.particles = if quick { 20_000 } else { 200_000 };
    exp.numerics.point_mass_forces = scheme.forces;
    exp.numerics.courant_signal = scheme.signal;
    let (pos, vel, mass) = repro::ic::power_law_disc(&exp.disc, exp.experiment.seed);
    let h0 = repro::ic::disc_initial_h(&exp.disc, exp.numerics.neighbours);
    let mut sim = Simulation::new(
        Particles::new(pos, vel, mass, h0)?,
        exp.point_masses(),
        exp.engine_config(&case),
        case.switch.build::<2>(case.alpha)?,
    )?;
    let blocks = (if quick { 1.0 } else { 2.0 } / exp.numerics.sample_interval_years).round();
    report(
        &format!(
            "2D planet disc (fig5.toml, B), block steps, {blocks} yr, {}",
            scheme.label()
        ),
        &mut sim,
        blocks as usize,
    )
}

/// `experiments/<stem>.toml` of the project, parsed, and its case B.
fn planet_file_and_case_b(
    stem: &str,
) -> anyhow::Result<(
    std::path::PathBuf,
    repro::planet_disc::PlanetExperiment,
    repro::planet_disc::PlanetCase,
)> {
    let file = project_root().join(format!("experiments/{stem}.toml"));
    let text =
        std::fs::read_to_string(&file).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let exp = repro::planet_disc::PlanetExperiment::parse(&text, &file)?;
    let case = exp
        .cases
        .iter()
        .find(|c| c.label == "B")
        .ok_or_else(|| anyhow::anyhow!("{}: no case labelled B", file.display()))?
        .clone();
    Ok((file, exp, case))
}

/// The workspace root.
fn project_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Where `planet2d-evolved` finds its disc: the checkpoint that [`EVOLVED_COMMAND`] writes.
const EVOLVED_DIR: &str = "target/bench/planet2d-evolved";

/// The command that makes `planet2d-evolved`'s disc (about 15 min on one core).
const EVOLVED_COMMAND: &str = "cargo xtask repro fig5_reduced --seeds 3 --case \"B #1\" --threads 1 --stop-at-years 200 --out target/bench/planet2d-evolved";

/// The disc of `experiments/fig5_reduced.toml` (50 000 particles, B, realisation 1) as its
/// run left it at 200 yr, the gap open and the wakes wound: the step-criterion mix of a long
/// Figure 5 run, which the first years of `planet2d` are not. It runs the file's step
/// scheme (its checkpoint is of that scheme); [`EVOLVED_COMMAND`] regenerates it.
fn planet_2d_evolved(o: Options) -> anyhow::Result<Timing> {
    let (file, mut exp, case) = planet_file_and_case_b("fig5_reduced")?;
    exp.experiment.seeds = 3;
    let (forces, signal) = (exp.numerics.point_mass_forces, exp.numerics.courant_signal);
    anyhow::ensure!(
        (o.scheme.forces, o.scheme.signal) == (forces, signal),
        "--case planet2d-evolved runs {}'s scheme ({forces:?}, {signal:?}), which its checkpoint was made with: leave out --point-mass-forces and --courant-signal or give those",
        file.display()
    );
    let dir = project_root().join(EVOLVED_DIR);
    let mut sim = repro::planet_disc::resume_realisation(&exp, &case, 0, exp.experiment.seed, &dir)
        .map_err(|e| anyhow::anyhow!("{e:#}\n(make the evolved disc first: {EVOLVED_COMMAND})"))?;
    let from = units::code_to_years(sim.time());
    let blocks = (if o.quick { 1.0 } else { 2.0 } / exp.numerics.sample_interval_years).round();
    report(
        &format!(
            "2D planet disc evolved (fig5_reduced.toml, B #1, from {from:.0} yr), block steps, {blocks} yr, {}",
            o.scheme.label()
        ),
        &mut sim,
        blocks as usize,
    )
}

/// Our tree against the kiddo crate's immutable kd-tree for the density gather, all j with
/// |r_i − r_j| < 2.2 h_i for every particle, on one thread. Kiddo answers only this
/// fixed-radius query; the symmetric lists also need the particles whose own, larger h_j
/// reaches i (`Tree::reaching_beyond`), which a plain kd-tree does not index.
fn compare_trees<const D: usize>(name: &str, sim: &Simulation<D>) {
    use kiddo::SquaredEuclidean;
    use kiddo::immutable::float::kdtree::ImmutableKdTree;
    use sph_core::neighbours::Tree;
    let p = &sim.particles;
    let n = p.len();
    let radius = |i: usize| 2.2 * p.smoothing_length[i];
    let start = Instant::now();
    let tree = Tree::build(&p.position, &p.smoothing_length);
    let ours_build = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let (mut found, mut ours_pairs) = (Vec::new(), 0usize);
    for i in 0..n {
        found.clear();
        tree.gather(&p.position[i], radius(i), &mut found);
        ours_pairs += found.len();
    }
    let ours_walk = start.elapsed().as_secs_f64();
    // The same queries as the engine asks them: one walk per leaf, then a scan per particle.
    let start = Instant::now();
    let mut groups = std::collections::BTreeMap::<u32, Vec<usize>>::new();
    for i in 0..n {
        groups.entry(tree.leaf_of(i)).or_default().push(i);
    }
    let (mut leaves, mut grouped_pairs) = (Vec::new(), 0usize);
    for members in groups.values() {
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        for &i in members {
            lo = lo.inf(&p.position[i]);
            hi = hi.sup(&p.position[i]);
        }
        let r_max = members.iter().map(|&i| radius(i)).fold(0.0, f64::max);
        leaves.clear();
        tree.leaves_near(&lo, &hi, r_max, &mut leaves);
        for &i in members {
            found.clear();
            tree.gather_among(&leaves, &p.position[i], radius(i), &mut found);
            grouped_pairs += found.len();
        }
    }
    let ours_grouped = start.elapsed().as_secs_f64();
    let points: Vec<[f64; D]> = p.position.iter().map(|x| (*x).into()).collect();
    let start = Instant::now();
    let kd: ImmutableKdTree<f64, u32, D, 32> = ImmutableKdTree::new_from_slice(&points);
    let kiddo_build = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let mut kiddo_pairs = 0usize;
    for (i, x) in points.iter().enumerate() {
        kiddo_pairs += kd
            .within_unsorted::<SquaredEuclidean>(x, radius(i) * radius(i))
            .len();
    }
    let kiddo_walk = start.elapsed().as_secs_f64();
    // A deterministic neighbour sum needs the candidates in a fixed order: sorted by index.
    let start = Instant::now();
    for (i, x) in points.iter().enumerate() {
        let mut within = kd.within_unsorted::<SquaredEuclidean>(x, radius(i) * radius(i));
        within.sort_unstable_by_key(|nb| nb.item);
    }
    let kiddo_sorted = start.elapsed().as_secs_f64();
    let per = |s: f64| s / n as f64 * 1e9;
    println!(
        "{name}, density gathers (r < 2.2 h_i), N = {n}, D = {D}, 1 thread: ours build {ours_build:.3} s, {:.0} ns/query per particle ({ours_pairs} pairs), {:.0} ns/query grouped by leaf ({grouped_pairs} pairs); kiddo 5 ImmutableKdTree (leaf 32) build {kiddo_build:.3} s, {:.0} ns/query unsorted ({kiddo_pairs} pairs), {:.0} ns/query sorted by index",
        per(ours_walk),
        per(ours_grouped),
        per(kiddo_walk),
        per(kiddo_sorted),
    );
}

/// The two benchmark cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Case {
    /// The paper's 2D ring, global steps.
    Ring2d,
    /// The 3D disc, block steps.
    Disc3d,
    /// The Figure 5 planet disc, 2D, block steps with few particles active.
    Planet2d,
    /// The Figure 5 disc at 50 000 particles evolved to 200 yr (a long run's step mix);
    /// its checkpoint is made by `repro fig5_reduced --stop-at-years 200`.
    Planet2dEvolved,
    /// The 3D disc built as Phantom's disc setup, with our time-step criteria.
    Disc3dPhantom,
    /// The same with Phantom's time-step criteria.
    Disc3dPhantomSteps,
}

/// Runs the chosen cases, each `repeat` times from the same initial state (the tree
/// comparison only on the first); with more than one run, a case ends with the median.
pub fn run(
    threads: Option<usize>,
    options: Options,
    case: Option<Case>,
    repeat: usize,
    switch: Option<switches::SwitchConfig>,
) -> anyhow::Result<()> {
    if let Some(s) = &switch {
        anyhow::ensure!(
            case == Some(Case::Ring2d),
            "--switch applies to `--case ring2d` only"
        );
        let name = format!("2D ring, switch {}", s.label());
        return repro::runner::with_threads(threads, || -> anyhow::Result<()> {
            let timings = (0..repeat)
                .map(|_| ring_2d_with(options, Some(s)))
                .collect::<anyhow::Result<Vec<_>>>()?;
            if repeat > 1 {
                summarise(&name, timings)?;
            }
            Ok(())
        })?;
    }
    type CaseRun = fn(Options) -> anyhow::Result<Timing>;
    let cases: [(Case, &str, CaseRun); 6] = [
        (Case::Ring2d, "2D ring", ring_2d),
        (Case::Disc3d, "3D disc", disc_3d),
        (Case::Planet2d, "2D planet disc", planet_2d),
        (
            Case::Planet2dEvolved,
            "2D planet disc evolved",
            planet_2d_evolved,
        ),
        (Case::Disc3dPhantom, "3D disc as Phantom's", disc_3d_phantom),
        (
            Case::Disc3dPhantomSteps,
            "3D disc as Phantom's, Phantom's criteria",
            disc_3d_phantom_steps,
        ),
    ];
    repro::runner::with_threads(threads, || -> anyhow::Result<()> {
        for (which, name, run_case) in cases {
            if case.is_some_and(|c| c != which) {
                continue;
            }
            if which == Case::Planet2dEvolved
                && case.is_none()
                && !project_root().join(EVOLVED_DIR).exists()
            {
                println!(
                    "{name}: skipped, no disc in {EVOLVED_DIR} (make it with: {EVOLVED_COMMAND})"
                );
                continue;
            }
            let timings = (0..repeat)
                .map(|k| {
                    run_case(Options {
                        compare: k == 0,
                        ..options
                    })
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            if repeat > 1 {
                summarise(name, timings)?;
            }
        }
        Ok(())
    })?
}

//! A run resumed from a checkpoint is bit-identical to an uninterrupted one.
mod common;
use sph_core::checkpoint::{CheckpointError, CheckpointKey, engine_digest};
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::particles::divergence;
use sph_core::switch::{SwitchContext, ViscositySwitch};
use sph_core::{Particles, Simulation, SimulationConfig, TimeStepping, Vector};
use std::f64::consts::PI;

/// A switch with memory, so that its state must survive the checkpoint: m_i relaxes half
/// way towards 1/(1 + |∇·v| h/c) at every step of particle i.
#[derive(Default)]
struct Memory(Vec<f64>);

impl ViscositySwitch<2> for Memory {
    fn name(&self) -> &str {
        "memory"
    }
    fn init(&mut self, n: usize) {
        self.0 = vec![1.0; n];
    }
    fn state(&self) -> Vec<f64> {
        self.0.clone()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        (state.len() == self.0.len())
            .then(|| self.0 = state.to_vec())
            .ok_or_else(|| "wrong length".into())
    }
    fn reindex(&mut self, indices: &[usize]) {
        sph_core::particles::reindex_by(&mut self.0, indices);
    }
    fn update(&mut self, ctx: &SwitchContext<'_, 2>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        let p = ctx.particles;
        active
            .iter()
            .map(|&i| {
                let i = i as usize;
                let x = divergence(&p.velocity_gradient[i]).abs() * p.smoothing_length[i]
                    / p.sound_speed[i];
                self.0[i] = 0.5 * self.0[i] + 0.5 / (1.0 + x);
                self.0[i]
            })
            .collect()
    }
}

/// A noisy 2D annulus (0.6 to 1.6) about a unit mass with pressure and AV, block steps, and
/// an accretion radius that takes the particles pushed inwards.
fn disc() -> (Particles<2>, SimulationConfig, Vec<PointMass>) {
    let mut rng = common::Rng(2024);
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for _ in 0..800 {
        let r = 0.6 + rng.uniform();
        let phi = 2.0 * PI * rng.uniform();
        let v = (1.0 / r).sqrt() * (1.0 + 0.02 * (rng.uniform() - 0.5));
        pos.push(Vector::<2>::new(r * phi.cos(), r * phi.sin()));
        vel.push(Vector::<2>::new(-v * phi.sin(), v * phi.cos()));
    }
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1e-6; n], 0.05).unwrap();
    let cfg = SimulationConfig {
        neighbours: 20.0,
        pressure: true,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.05 },
        alpha: 1.0,
        beta: 2.0,
        dt_max: 0.25,
        max_levels: 10,
        stepping: TimeStepping::Block,
        ..Default::default()
    };
    (
        p,
        cfg,
        vec![PointMass::star(1.0).with_accretion_radius(0.65)],
    )
}

fn assert_same(a: &Simulation<2>, b: &Simulation<2>) {
    let (p, q) = (&a.particles, &b.particles);
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    assert_eq!(p.id, q.id);
    assert_eq!(p.position, q.position);
    assert_eq!(p.velocity, q.velocity);
    assert_eq!(p.smoothing_length, q.smoothing_length);
    assert_eq!(p.density, q.density);
    assert_eq!(p.av_multiplier, q.av_multiplier);
    assert_eq!(p.acceleration, q.acceleration);
    assert_eq!(a.levels(), b.levels());
    let (s, t) = (a.stats(), b.stats());
    assert_eq!(
        (s.substeps, s.particle_updates, s.interactions),
        (t.substeps, t.particle_updates, t.interactions)
    );
    assert_eq!(s.av_dissipated.to_bits(), t.av_dissipated.to_bits());
    assert_eq!(a.accreted(), b.accreted());
}

fn key(parameters: &str, code: u64) -> CheckpointKey<'_> {
    CheckpointKey { parameters, code }
}

#[test]
fn a_resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    let (p, cfg, masses) = disc();
    let mut whole = Simulation::new(
        p.clone(),
        masses.clone(),
        cfg.clone(),
        Box::new(Memory::default()),
    )
    .unwrap();
    for _ in 0..8 {
        whole.advance_block().unwrap();
    }
    let mut first =
        Simulation::new(p, masses.clone(), cfg.clone(), Box::new(Memory::default())).unwrap();
    for _ in 0..4 {
        first.advance_block().unwrap();
    }
    let dir = std::env::temp_dir().join(format!("sph-av-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    first.write_checkpoint(&path, &key("disc v1", 7)).unwrap();
    assert!(
        !path.with_extension("tmp").exists(),
        "the temporary file is renamed"
    );
    let mut resumed = Simulation::resume(
        &path,
        &key("disc v1", 7),
        masses.clone(),
        cfg.clone(),
        Box::new(Memory::default()),
    )
    .unwrap();
    assert_same(&first, &resumed);
    // The timings travel with the state: a run's speed is known across resumes.
    assert_eq!(
        first.stats().phase_seconds.as_array(),
        resumed.stats().phase_seconds.as_array()
    );
    assert!(first.stats().phase_seconds.as_array().iter().sum::<f64>() > 0.0);
    assert_eq!(resumed.stats().untimed_updates, 0);
    for _ in 0..4 {
        resumed.advance_block().unwrap();
    }
    assert!(
        whole.accreted()[0].particles > 0,
        "the test should exercise accretion"
    );
    assert!(
        whole.stats().substeps > 8 * 2,
        "and block steps below dt_max"
    );
    assert_same(&whole, &resumed);

    // Another experiment's checkpoint, or a damaged file, is refused with a reason.
    let other = Simulation::resume(
        &path,
        &key("disc v2", 7),
        masses.clone(),
        cfg.clone(),
        Box::new(Memory::default()),
    );
    assert!(matches!(other, Err(CheckpointError::Mismatch { .. })));
    // So is one written by code whose arithmetic differs.
    let changed = Simulation::resume(
        &path,
        &key("disc v1", 8),
        masses.clone(),
        cfg.clone(),
        Box::new(Memory::default()),
    );
    assert!(
        matches!(
            changed,
            Err(CheckpointError::CodeChanged {
                saved: 7,
                now: 8,
                ..
            })
        ),
        "{:?}",
        changed.err()
    );
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let cut = Simulation::resume(
        &path,
        &key("disc v1", 7),
        masses,
        cfg,
        Box::new(Memory::default()),
    );
    assert!(
        matches!(cut, Err(CheckpointError::Format { .. })),
        "{:?}",
        cut.err()
    );
}

/// A checkpoint damaged anywhere (one flipped bit, or 4 KiB of 0xFF written over its middle)
/// is refused by its checksum, and the error says so.
#[test]
fn a_damaged_checkpoint_is_refused() {
    let (p, cfg, masses) = disc();
    let mut sim =
        Simulation::new(p, masses.clone(), cfg.clone(), Box::new(Memory::default())).unwrap();
    sim.advance_block().unwrap();
    let dir = std::env::temp_dir().join(format!("sph-av-ckpt-damaged-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    sim.write_checkpoint(&path, &key("disc", 7)).unwrap();
    let good = std::fs::read(&path).unwrap();
    assert!(good.len() > 3 * 4096, "the test needs a file over 12 KiB");
    let mut flipped = good.clone();
    flipped[good.len() / 3] ^= 0x10;
    let mut overwritten = good.clone();
    let mid = good.len() / 2;
    overwritten[mid..mid + 4096].fill(0xFF);
    for damaged in [flipped, overwritten] {
        std::fs::write(&path, &damaged).unwrap();
        let r = Simulation::resume(
            &path,
            &key("disc", 7),
            masses.clone(),
            cfg.clone(),
            Box::new(Memory::default()),
        );
        match r {
            Err(e @ CheckpointError::Format { .. }) => {
                assert!(e.to_string().contains("damaged"), "{e}")
            }
            other => panic!("accepted or wrong error: {:?}", other.err()),
        }
    }
    std::fs::write(&path, &good).unwrap();
    assert!(
        Simulation::resume(
            &path,
            &key("disc", 7),
            masses,
            cfg,
            Box::new(Memory::default())
        )
        .is_ok()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file of version 2 (before the code digest, timings and time-step criterion counts were
/// recorded) is still resumed, on the parameters alone, and continues bit-identically: the
/// same checkpoint with the version set to 2 and those fields taken out.
#[test]
fn a_checkpoint_without_a_code_digest_is_resumed_on_its_parameters() {
    let (p, cfg, masses) = disc();
    // Files of that version come from runs with the pull in the SPH step.
    let cfg = SimulationConfig {
        point_mass_forces: sph_core::PointMassForces::InStep,
        ..cfg
    };
    let mut sim =
        Simulation::new(p, masses.clone(), cfg.clone(), Box::new(Memory::default())).unwrap();
    sim.advance_block().unwrap();
    let dir = std::env::temp_dir().join(format!("sph-av-ckpt-v2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    sim.write_checkpoint(&path, &key("disc", 7)).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 7);
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    // Version 5's checksum goes too, and version 6's substep flag (0: this run puts the
    // pull in the SPH step, as every run did then) before the end marker.
    bytes.truncate(bytes.len() - 4);
    let flag = bytes.len() - 8 - 4;
    assert_eq!(
        u32::from_le_bytes(bytes[flag..flag + 4].try_into().unwrap()),
        0
    );
    bytes.drain(flag..flag + 4);
    let at = 8 + 4 + 4 + 8 + 8 + "disc".len();
    assert_eq!(u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()), 7);
    bytes.drain(at..at + 8);
    // Version 7's depth of the tick grid, after the clock: the file's max_levels then.
    assert_eq!(
        u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()),
        10
    );
    bytes.drain(at + 8..at + 12);
    // And the timings (a length and 7 phase times, the untimed updates) and the 5
    // criterion counts that follow the clock (8), refits (4) and counters (3 × 8 + 8).
    let timings = at + 8 + 4 + 24 + 8;
    assert_eq!(
        u64::from_le_bytes(bytes[timings..timings + 8].try_into().unwrap()),
        7
    );
    bytes.drain(timings..timings + 8 + 7 * 8 + 8 + 5 * 8);
    std::fs::write(&path, &bytes).unwrap();
    let resumed = Simulation::resume(
        &path,
        &key("disc", 99),
        masses,
        cfg,
        Box::new(Memory::default()),
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let mut resumed = resumed.unwrap();
    assert_same(&sim, &resumed);
    // It kept no timings: every update so far is untimed.
    assert_eq!(
        resumed.stats().untimed_updates,
        sim.stats().particle_updates
    );
    assert_eq!(resumed.stats().phase_seconds.as_array(), [0.0; 7]);
    sim.advance_block().unwrap();
    resumed.advance_block().unwrap();
    assert_same(&sim, &resumed);
}

/// The engine digest is a property of the code: the same for the same kernel, step scheme and
/// switch (computed twice, on one thread and on two), different for another kernel, switch,
/// point-mass scheme or Courant signal speed (the runs take other paths).
#[test]
fn the_engine_digest_repeats_and_tells_kernels_schemes_and_switches_apart() {
    use sph_core::switch::NoSwitch;
    use sph_core::{CourantSignal, Kernel, PointMassForces};
    let run = |kernel: Kernel| SimulationConfig {
        kernel,
        ..Default::default()
    };
    let a = engine_digest::<2>(&run(Kernel::CubicSpline), Box::new(NoSwitch)).unwrap();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| engine_digest::<2>(&run(Kernel::CubicSpline), Box::new(NoSwitch)).unwrap())
    };
    let (b, c) = (on(1), on(2));
    let digest = |cfg: SimulationConfig| engine_digest::<2>(&cfg, Box::new(NoSwitch)).unwrap();
    let wendland = digest(run(Kernel::WendlandC2));
    let memory =
        engine_digest::<2>(&run(Kernel::CubicSpline), Box::new(Memory::default())).unwrap();
    let three = engine_digest::<3>(&run(Kernel::CubicSpline), Box::new(NoSwitch)).unwrap();
    // The four schemes (the default among them) take four paths.
    let scheme = |point_mass_forces, courant_signal| {
        digest(SimulationConfig {
            point_mass_forces,
            courant_signal,
            ..run(Kernel::CubicSpline)
        })
    };
    let schemes = [
        scheme(PointMassForces::InStep, CourantSignal::Monaghan),
        scheme(PointMassForces::InStep, CourantSignal::Phantom),
        scheme(PointMassForces::Substepped, CourantSignal::Monaghan),
        scheme(PointMassForces::Substepped, CourantSignal::Phantom),
    ];
    eprintln!("{a:016x} {wendland:016x} {memory:016x} {three:016x} {schemes:016x?}");
    for (k, x) in schemes.iter().enumerate() {
        assert!(schemes[k + 1..].iter().all(|y| y != x), "{schemes:x?}");
    }
    assert!(schemes.contains(&a));
    assert_eq!(a, b);
    assert_eq!(a, c);
    for other in [wendland, memory, three] {
        assert_ne!(a, other);
    }
}

/// With the pull substepped, the checkpoint carries each particle's substep level, SPH
/// acceleration and pull: the resumed run is bit-identical to the uninterrupted one
/// (accretion at substeps included), and a configuration that puts the pull in the SPH step
/// refuses the file with a reason.
#[test]
fn a_resumed_substepped_run_is_bit_identical_to_an_uninterrupted_one() {
    let (p, cfg, masses) = disc();
    let cfg = SimulationConfig {
        point_mass_forces: sph_core::PointMassForces::Substepped,
        ..cfg
    };
    let new = |p: Particles<2>| {
        Simulation::new(p, masses.clone(), cfg.clone(), Box::new(Memory::default())).unwrap()
    };
    let mut whole = new(p.clone());
    for _ in 0..8 {
        whole.advance_block().unwrap();
    }
    let mut first = new(p);
    for _ in 0..4 {
        first.advance_block().unwrap();
    }
    let dir = std::env::temp_dir().join(format!("sph-av-ckpt-sub-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    first.write_checkpoint(&path, &key("disc", 7)).unwrap();
    let resume = |cfg: SimulationConfig| {
        Simulation::resume(
            &path,
            &key("disc", 7),
            masses.clone(),
            cfg,
            Box::new(Memory::default()),
        )
    };
    let mut resumed = resume(cfg.clone()).unwrap();
    let in_step = resume(SimulationConfig {
        point_mass_forces: sph_core::PointMassForces::InStep,
        ..cfg.clone()
    });
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        matches!(&in_step, Err(CheckpointError::Format { why, .. }) if why.contains("substepped")),
        "{:?}",
        in_step.err()
    );
    assert_eq!(
        first.stats().point_mass_substeps,
        resumed.stats().point_mass_substeps
    );
    for _ in 0..4 {
        resumed.advance_block().unwrap();
    }
    assert!(whole.accreted()[0].particles > 0, "accretion is exercised");
    assert!(
        whole.stats().point_mass_substeps > whole.stats().particle_updates,
        "and substeps inside SPH steps: {:?}",
        whole.stats()
    );
    assert_same(&whole, &resumed);
    assert_eq!(whole.substep_levels(), resumed.substep_levels());
}

/// The tick grid deepens by itself: a run that starts two levels deep (smallest step
/// dt_max/4, where the annulus's orbit fraction asks for dt_max/16 and less) is, to the
/// last bit, the run that starts ten levels deep, under both integrators, and resumes from
/// a checkpoint written after it deepened (the clock is scaled by a power of two, which
/// leaves every time and step in f64 the same number).
#[test]
fn a_tick_grid_that_deepens_is_the_grid_that_started_deep() {
    for forces in [
        sph_core::PointMassForces::Substepped,
        sph_core::PointMassForces::InStep,
    ] {
        let (p, cfg, masses) = disc();
        let deep = SimulationConfig {
            point_mass_forces: forces,
            ..cfg
        };
        let shallow = SimulationConfig {
            max_levels: 2,
            ..deep.clone()
        };
        let new = |cfg: &SimulationConfig| {
            Simulation::new(
                p.clone(),
                masses.clone(),
                cfg.clone(),
                Box::new(Memory::default()),
            )
            .unwrap()
        };
        let (mut started_deep, mut deepening) = (new(&deep), new(&shallow));
        assert_eq!(started_deep.tick_grid_depth(), 10);
        for _ in 0..4 {
            started_deep.advance_block().unwrap();
            deepening.advance_block().unwrap();
        }
        let depth = deepening.tick_grid_depth();
        let deepest = deepening
            .levels()
            .iter()
            .chain(deepening.substep_levels())
            .copied()
            .max()
            .unwrap();
        assert!(
            depth > 2 && depth == deepest.max(2),
            "{forces:?}: depth {depth}, deepest level {deepest}"
        );
        assert_same(&started_deep, &deepening);
        let dir = std::env::temp_dir().join(format!("sph-av-deepen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{forces:?}.ckpt"));
        deepening
            .write_checkpoint(&path, &key("deepening", 1))
            .unwrap();
        let mut resumed = Simulation::resume(
            &path,
            &key("deepening", 1),
            masses.clone(),
            shallow.clone(),
            Box::new(Memory::default()),
        )
        .unwrap();
        assert_eq!(resumed.tick_grid_depth(), depth);
        for _ in 0..4 {
            started_deep.advance_block().unwrap();
            resumed.advance_block().unwrap();
        }
        assert_same(&started_deep, &resumed);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A switch that blows the digest's small run up (here: a multiplier of 1e6 from the second
/// step on, so that the AV flings the gas until a step falls below the deepest level) still
/// gives a digest, the same one each time and on any thread count, and not the digest of a
/// switch that lets the run finish: a run's switch can never stop the run before it starts.
#[test]
fn a_switch_that_makes_the_digest_run_fail_still_gets_a_digest() {
    #[derive(Default)]
    struct Runaway(usize);
    impl ViscositySwitch<2> for Runaway {
        fn name(&self) -> &str {
            "runaway"
        }
        fn update(&mut self, _: &SwitchContext<'_, 2>, active: &[u32], _: &[f64]) -> Vec<f64> {
            self.0 += 1;
            vec![if self.0 > 1 { 1e6 } else { 1.0 }; active.len()]
        }
    }
    let run = SimulationConfig::default();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| engine_digest::<2>(&run, Box::new(Runaway::default())))
            .expect("a digest, not an error")
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one, two);
    let finishing = engine_digest::<2>(&run, Box::new(sph_core::switch::NoSwitch)).unwrap();
    assert_ne!(one, finishing);
}

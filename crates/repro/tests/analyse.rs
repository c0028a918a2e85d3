//! `analyse`: the paper's diagnostics on snapshots of other codes, checked on velocity
//! fields with exact answers and on Phantom's dumps (`fixtures/phantom/`).

use repro::analyse::{AnalyseOptions, Input, analyse_file, measure};
use repro::readers::Wanted;
use repro::readers::phantom::read as phantom_input;
use sph_core::Vector;
use sph_core::eos::SoundSpeed;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/phantom")
        .join(name)
}

/// A square lattice of spacing 0.1 au filling 4 < R < 6 au, with velocities `v(x)`.
fn lattice(v: &dyn Fn(&Vector<2>) -> Vector<2>) -> Input<2> {
    let dx = 0.1;
    let mut position = Vec::new();
    for i in -60..=60 {
        for j in -60..=60 {
            let x = Vector::<2>::new(i as f64 * dx, j as f64 * dx);
            if (4.0..6.0).contains(&x.norm()) {
                position.push(x);
            }
        }
    }
    let n = position.len();
    Input {
        path: PathBuf::from("lattice"),
        format: "a test lattice".into(),
        notes: Vec::new(),
        time_years: 0.0,
        velocity: Some(position.iter().map(v).collect()),
        position,
        mass: vec![1e-6; n],
        smoothing_length: vec![1.2 * dx; n],
        hfact: 1.2,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.0 },
        inactive: 0,
    }
}

/// The particles further than 2h (0.24 au) from the lattice's edges, whose neighbourhoods
/// are the lattice's own, symmetric under x → −x, y → −y and x ↔ y.
fn interior(input: &Input<2>) -> Vec<usize> {
    (0..input.position.len())
        .filter(|&i| (4.5..5.5).contains(&input.position[i].norm()))
        .collect()
}

#[test]
fn balsara_is_zero_in_rigid_rotation_and_one_in_expansion() {
    // On a lattice's symmetric neighbourhood the SPH estimate of ∇v for a linear field is
    // the exact gradient times a multiple of the identity, so ∇·v of a rotation and ∇×v of
    // an expansion are zero to round-off: B = |∇·v|/(|∇·v| + |∇×v|) is 0 and 1 (c = 0
    // leaves out the 10⁻⁴ c/h term).
    let rotation = lattice(&|x| Vector::<2>::new(-x[1], x[0]) * 0.3);
    let m = measure(&rotation, (4.0, 6.0), 8, false).unwrap();
    let s = m.switches.as_ref().unwrap();
    for &i in &interior(&rotation) {
        assert!(s.balsara[i].abs() < 1e-9, "rotation: B = {}", s.balsara[i]);
    }
    let expansion = lattice(&|x| x * 0.3);
    let m = measure(&expansion, (4.0, 6.0), 8, false).unwrap();
    let s = m.switches.as_ref().unwrap();
    for &i in &interior(&expansion) {
        assert!(
            (s.balsara[i] - 1.0).abs() < 1e-9,
            "expansion: B = {}",
            s.balsara[i]
        );
        assert_eq!(s.balsara_zero_where_diverging[i], 0.0);
    }
}

#[test]
fn nk_is_zero_on_a_keplerian_disc_and_not_on_a_rigid_one() {
    // Keplerian: every velocity is perpendicular to its radius and v² r = GM for all, so
    // no neighbour is anomalous (NK = 0 everywhere, edges included). Rigid rotation:
    // v² r ∝ r³ varies by ±3 × 2h/R ≈ ±14 % across a neighbourhood at 5 au, beyond ε = 3 %.
    let kepler = lattice(&|x| Vector::<2>::new(-x[1], x[0]) * x.norm().powf(-1.5));
    let m = measure(&kepler, (4.0, 6.0), 8, false).unwrap();
    let s = m.switches.as_ref().unwrap();
    assert!(s.nk.iter().all(|&v| v == 0.0));
    assert!(s.nk_absolute.iter().all(|&v| v == 0.0));
    let rigid = lattice(&|x| Vector::<2>::new(-x[1], x[0]) * 0.3);
    let m = measure(&rigid, (4.0, 6.0), 8, false).unwrap();
    let s = m.switches.as_ref().unwrap();
    for &i in &interior(&rigid) {
        assert!(s.nk[i] > 0.3, "rigid rotation: NK = {}", s.nk[i]);
    }
}

#[test]
fn our_h_on_phantom_s_particles_is_phantom_s_h() {
    // Both codes solve h = hfact (m/ρ)^(1/3) with ρ the M4 kernel sum; Phantom to its
    // tolh = 1e-4 (discform.in), ours to 1e-6. The same particles must give the same h to
    // Phantom's tolerance.
    for name in ["ring_t0", "ring_discform_t1orbit", "ring_standard_t1orbit"] {
        let input = phantom_input(&fixture(name), Wanted::Everything).unwrap();
        let m = measure(&input, (6.0, 14.0), 16, false).unwrap();
        assert!(
            m.h_difference.1 < 1e-4,
            "{name}: |h_ours/h − 1| up to {}",
            m.h_difference.1
        );
    }
}

#[test]
fn a_small_dump_needs_positions_only() {
    let dir = std::env::temp_dir().join(format!("analyse-small-{}", std::process::id()));
    let opts = AnalyseOptions {
        radii: Some((6.0, 14.0)),
        bins: 16,
        positions_only: false,
        out: dir.clone(),
        progress: false,
    };
    let small = fixture("ring_small_dump_t0.1orbit");
    let err = analyse_file(&small, &opts).unwrap_err().to_string();
    assert!(
        err.contains("small dump") && err.contains("--positions-only"),
        "{err}"
    );
    assert!(!err.contains('\n'));
    let done = analyse_file(
        &small,
        &AnalyseOptions {
            positions_only: true,
            ..opts
        },
    )
    .unwrap();
    let md = std::fs::read_to_string(&done.summary).unwrap();
    assert!(
        md.contains("Not measured: the file holds no velocities"),
        "{md}"
    );
    for suffix in [
        "_profile.csv",
        "_particles.parquet",
        "_alignments.png",
        "_alignments.svg",
    ] {
        assert!(
            dir.join(format!("ring_small_dump_t0_1orbit{suffix}"))
                .exists(),
            "{suffix}"
        );
    }
    assert!(!dir.join("ring_small_dump_t0_1orbit_balsara.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn our_parquet_snapshots_are_analysed_too() {
    // A rigid rotation written as one of our snapshots and read back through `analyse`:
    // the particle file's B is 0 in the interior, as measured on the lattice directly.
    let input = lattice(&|x| Vector::<2>::new(-x[1], x[0]) * 0.3);
    let n = input.position.len();
    let snap = repro::snapshot::ParticleSnapshot {
        dimensions: 2,
        time_years: 1.5,
        kernel: "CubicSpline".into(),
        hfact: 1.2,
        id: (0..n as u32).collect(),
        position: (0..2)
            .map(|k| input.position.iter().map(|x| x[k]).collect())
            .collect(),
        velocity: (0..2)
            .map(|k| {
                input
                    .velocity
                    .as_ref()
                    .unwrap()
                    .iter()
                    .map(|v| v[k])
                    .collect()
            })
            .collect(),
        smoothing_length: input.smoothing_length.clone(),
        density: vec![1.0; n],
        mass: input.mass.clone(),
        av_multiplier: vec![1.0; n],
    };
    let dir = std::env::temp_dir().join(format!("analyse-ours-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rotation.parquet");
    snap.write(&path).unwrap();
    let done = analyse_file(
        &path,
        &AnalyseOptions {
            radii: None,
            bins: 8,
            positions_only: false,
            out: dir.clone(),
            progress: false,
        },
    )
    .unwrap();
    assert_eq!((done.particles, done.dimensions), (n, 2));
    let file = std::fs::File::open(dir.join("rotation_parquet_particles.parquet")).unwrap();
    use polars::prelude::*;
    let frame = ParquetReader::new(file).finish().unwrap();
    let b: Vec<f64> = frame
        .column("balsara")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    for &i in &interior(&input) {
        assert!(b[i].abs() < 1e-9, "B = {}", b[i]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn phantom_ring_numbers() {
    // Our numbers on Phantom's three full dumps, pinned (4 significant digits).
    let mut snap = String::new();
    for name in ["ring_t0", "ring_discform_t1orbit", "ring_standard_t1orbit"] {
        let input = phantom_input(&fixture(name), Wanted::Everything).unwrap();
        let m = measure(&input, (6.0, 14.0), 16, false).unwrap();
        snap.push_str(&format!(
            "{name}: {} particles, {} inactive, Σ_max {:.4e}\n",
            input.position.len(),
            input.inactive,
            m.profile.maximum()
        ));
        for (label, s) in m.switches.as_ref().unwrap().summaries() {
            snap.push_str(&format!(
                "  {label}: mean {:.4} median {:.4} >0.3 {:.4} >0.6 {:.4}\n",
                s.mean, s.median, s.fraction_above_low, s.fraction_above_high
            ));
        }
        for (label, a) in [
            ("with self", &m.alignments_with_self),
            ("neighbours only", &m.alignments_neighbours_only),
        ] {
            snap.push_str(&format!(
                "  δA± {label}: {:.3} {:.3} (measured {:.2})\n",
                a.prograde_percent, a.retrograde_percent, a.measured_percent
            ));
        }
    }
    insta::assert_snapshot!("phantom_ring_analysed", snap);
}

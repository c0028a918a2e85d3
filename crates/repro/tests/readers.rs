//! The snapshot readers behind one trait: each format is recognised by its first bytes, a
//! file no reader takes is refused in one line that names the formats, and a file read
//! through the trait gives what its own reader gives.

use repro::readers::{AnySnapshot, READERS, Wanted, read};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/phantom")
        .join(name)
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-av-readers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn each_format_is_recognised_by_its_own_reader_only() {
    let phantom = std::fs::read(fixture("ring_t0")).unwrap();
    let ours = temp("ours.parquet");
    let snap = repro::snapshot::ParticleSnapshot {
        dimensions: 2,
        time_years: 1.5,
        kernel: "CubicSpline".into(),
        hfact: 1.2,
        id: vec![0, 1, 2],
        position: vec![vec![1.0, 2.0, 3.0], vec![0.0, 0.5, 1.0]],
        velocity: vec![vec![0.0; 3], vec![1.0; 3]],
        smoothing_length: vec![0.1; 3],
        density: vec![1.0; 3],
        mass: vec![1e-6; 3],
        av_multiplier: vec![1.0; 3],
    };
    snap.write(&ours).unwrap();
    let parquet = std::fs::read(&ours).unwrap();
    for (bytes, format) in [
        (&phantom, "Phantom dump"),
        (&parquet, "sph-av Parquet snapshot"),
    ] {
        let head = &bytes[..64];
        let takers: Vec<&str> = READERS
            .iter()
            .filter(|r| r.recognises(head))
            .map(|r| r.format())
            .collect();
        assert_eq!(takers, [format]);
    }
    // Through the trait, our snapshot comes back in its dimension with its values.
    match read(&ours, Wanted::Everything).unwrap() {
        AnySnapshot::Two(p) => {
            assert_eq!(p.position[2][1], 1.0);
            assert_eq!(p.time_years, 1.5);
            assert_eq!(p.hfact, 1.2);
        }
        AnySnapshot::Three(_) => panic!("a 2D snapshot read as 3D"),
    }
}

#[test]
fn a_phantom_dump_through_the_trait_is_its_reader_s() {
    let AnySnapshot::Three(p) = read(&fixture("ring_t0"), Wanted::Everything).unwrap() else {
        panic!("Phantom's dumps are 3D");
    };
    let direct = repro::readers::phantom::read(&fixture("ring_t0"), Wanted::Everything).unwrap();
    assert_eq!(p.position, direct.position);
    assert_eq!(p.smoothing_length, direct.smoothing_length);
    assert!(p.position.len() > 10_000 && p.velocity.is_some());
}

#[test]
fn a_foreign_or_cut_file_is_one_line_naming_the_file() {
    let foreign = temp("notes.txt");
    std::fs::write(&foreign, "x, y, z\n1, 2, 3\n").unwrap();
    let err = format!("{:#}", read(&foreign, Wanted::Everything).unwrap_err());
    assert!(
        err.contains("notes.txt") && err.contains("not a snapshot we read"),
        "{err}"
    );
    assert!(
        err.contains("Phantom dump") && err.contains("sph-av Parquet snapshot"),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
    // A Phantom dump cut after its header is recognised, and its reader says what is wrong.
    let whole = std::fs::read(fixture("ring_t0")).unwrap();
    let cut = temp("ring_cut");
    std::fs::write(&cut, &whole[..whole.len() / 2]).unwrap();
    let err = format!("{:#}", read(&cut, Wanted::Everything).unwrap_err());
    assert!(err.contains("ring_cut"), "{err}");
    assert!(!err.contains('\n'), "{err}");
    let empty = temp("empty");
    std::fs::write(&empty, b"").unwrap();
    let err = format!("{:#}", read(&empty, Wanted::Everything).unwrap_err());
    assert!(err.contains("not a snapshot we read"), "{err}");
}

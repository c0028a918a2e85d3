//! What the CI-scale tests share: the project root, scratch folders, and what every kind's
//! test checks of the particle snapshots it writes. (Each test binary uses a part of it.)
#![allow(dead_code)]

use polars::prelude::*;
use std::path::{Path, PathBuf};

/// The project root (where `experiments/` is).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An empty scratch folder for one test, unique to this process.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-av-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A snapshot file: sarracen's columns (x, y, vx, vy, h, rho, m) plus id and the AV
/// multiplier, every value finite, h, ρ, m > 0, the units in the metadata, and the grad-h
/// relation h = hfact (m/ρ)^(1/2) of the engine's 2D density solve on every particle, to
/// 1e-4 (the solve's tolerance is 1e-6 in h; the metadata's hfact comes from one particle).
pub fn assert_snapshot(path: &Path, particles: std::ops::RangeInclusive<usize>) {
    let mut reader = ParquetReader::new(std::fs::File::open(path).expect("snapshot written"));
    let kv: Vec<(String, String)> = reader
        .get_metadata()
        .unwrap()
        .key_value_metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .map(|k| (k.key, k.value.unwrap_or_default()))
        .collect();
    let get = |key: &str| {
        kv.iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("{}: no `{key}` in the metadata", path.display()))
    };
    assert!(get("units").contains("au"), "{}", path.display());
    assert_eq!(get("dimensions"), "2");
    let hfact: f64 = get("hfact").parse().unwrap();
    let frame = reader.finish().unwrap();
    let names: Vec<&str> = frame
        .get_column_names()
        .iter()
        .map(|s| s.as_str())
        .collect();
    assert_eq!(
        names,
        ["id", "x", "y", "vx", "vy", "h", "rho", "m", "av_multiplier"],
        "{}",
        path.display()
    );
    assert!(
        particles.contains(&frame.height()),
        "{}: {} particles, expected {particles:?}",
        path.display(),
        frame.height()
    );
    let col = |name: &str| -> Vec<f64> {
        frame
            .column(name)
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect()
    };
    for name in ["x", "y", "vx", "vy", "av_multiplier"] {
        assert!(
            col(name).iter().all(|v| v.is_finite()),
            "{name} in {}",
            path.display()
        );
    }
    let (h, rho, m) = (col("h"), col("rho"), col("m"));
    for i in 0..h.len() {
        assert!(
            h[i] > 0.0 && rho[i] > 0.0 && m[i] > 0.0,
            "particle {i} of {}",
            path.display()
        );
        let expected = hfact * (m[i] / rho[i]).sqrt();
        assert!(
            (h[i] / expected - 1.0).abs() < 1e-4,
            "{}: particle {i}: h = {} but hfact (m/ρ)^½ = {expected}",
            path.display(),
            h[i]
        );
    }
}

/// Every `.parquet` in `dir` is a snapshot as [`assert_snapshot`] checks, and there are
/// `count` of them.
pub fn assert_snapshots(dir: &Path, count: usize, particles: std::ops::RangeInclusive<usize>) {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|_| panic!("{} was not written", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
        .collect();
    assert_eq!(files.len(), count, "{}: {files:?}", dir.display());
    for f in files {
        assert_snapshot(&f, particles.clone());
    }
}

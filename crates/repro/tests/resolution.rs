//! The resolution study on member tables made by hand, with answers known in advance, and
//! on the columns the planet-disc kind really writes (at CI scale).

use polars::prelude::*;
use repro::Scale;
use repro::runner::RunOptions;
use std::path::{Path, PathBuf};

mod common;
use common::root;

/// A member folder as `repro` writes it: run.toml with its scale, and the table.
fn member(dir: &Path, name: &str, particles: u64, gap_b: f64, gap_nk: f64, scale: &str) {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("run.toml"), format!("scale = \"{scale}\"\n")).unwrap();
    let mut frame = df!(
        "case" => ["B", "NK"],
        "gap_depth" => [gap_b, gap_nk],
        "gap_width_au" => [3.5, 3.5],
        "mean_multiplier_away" => [0.27, 0.06],
        "mean_multiplier_wake" => [0.30, 0.12],
        "particles" => [particles, particles],
        "updates_per_particle_year" => [30.0, 25.0],
        "wake_contrast_9au" => [3.0, 3.2],
    )
    .unwrap();
    ParquetWriter::new(std::fs::File::create(d.join(format!("{name}.parquet"))).unwrap())
        .finish(&mut frame)
        .unwrap();
}

fn study(dir: &Path, members: &[&str]) -> PathBuf {
    let file = dir.join("study.toml");
    let list: Vec<String> = members.iter().map(|m| format!("{m:?}")).collect();
    std::fs::write(
        &file,
        format!(
            "[experiment]\nname = \"study\"\ndescription = \"test\"\nkind = \"resolution_study\"\nseed = 1\n[study]\nmembers = [{}]\nresults = {:?}\ncompare = [\"B\", \"NK\"]\n",
            list.join(", "),
            dir.display().to_string()
        ),
    )
    .unwrap();
    file
}

#[test]
fn the_study_tabulates_the_members_and_follows_the_sign_of_b_minus_nk() {
    let dir = std::env::temp_dir().join(format!("sph-av-test-resolution-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // Gap depth B − NK: −0.02, −0.01, −0.005 (keeps its sign); wake contrast −0.2 at every N.
    member(&dir, "n1", 1000, 0.50, 0.52, "paper");
    member(&dir, "n2", 2000, 0.49, 0.50, "paper");
    member(&dir, "n4", 4000, 0.48, 0.485, "paper");
    let opts = RunOptions {
        scale: Scale::Paper,
        out: Some(dir.join("out")),
        progress: false,
        ..Default::default()
    };
    let md = repro::resolution::repro(&study(&dir, &["n1", "n2", "n4"]), &root(), &opts).unwrap();
    assert!(
        md.contains("| quantity | case | N = 1000 (n1) | N = 2000 (n2) | N = 4000 (n4) |"),
        "{md}"
    );
    assert!(
        md.contains("| gap depth Σ/Σ₀ at R_p | B | 0.5000 | 0.4900 | 0.4800 |"),
        "{md}"
    );
    assert!(
        md.contains("| wake contrast at 9 au | NK | 3.200 | 3.200 | 3.200 |"),
        "{md}"
    );
    assert!(
        md.contains("- gap depth Σ/Σ₀ at R_p: -0.0200 (N = 1000), -0.0100 (N = 2000), -0.00500 (N = 4000): keeps its sign"),
        "{md}"
    );
    // A member whose difference turns over.
    member(&dir, "n8", 8000, 0.49, 0.48, "paper");
    let md = repro::resolution::repro(&study(&dir, &["n1", "n2", "n8"]), &root(), &opts).unwrap();
    assert!(md.contains("(N = 8000): changes sign"), "{md}");
    // A member where the two cases are equal: zero is neither sign.
    member(&dir, "n0", 16000, 0.49, 0.49, "paper");
    let md = repro::resolution::repro(&study(&dir, &["n1", "n0"]), &root(), &opts).unwrap();
    assert!(
        md.contains("-0.0200 (N = 1000), 0 (N = 16000): is zero at some N"),
        "{md}"
    );
    // Zero at one N does not hide a change of sign at another.
    let md = repro::resolution::repro(&study(&dir, &["n1", "n0", "n8"]), &root(), &opts).unwrap();
    assert!(md.contains("(N = 8000): changes sign"), "{md}");
    assert!(dir.join("out/study.csv").exists() && dir.join("out/study.parquet").exists());

    // A member run at another scale, or not run at all, is refused by name.
    member(&dir, "ci", 500, 0.5, 0.5, "ci");
    let err = repro::resolution::repro(&study(&dir, &["n1", "ci"]), &root(), &opts).unwrap_err();
    assert!(
        format!("{err:#}").contains("run at scale `ci`, the study asks `paper`"),
        "{err:#}"
    );
    let err =
        repro::resolution::repro(&study(&dir, &["n1", "absent"]), &root(), &opts).unwrap_err();
    assert!(
        format!("{err:#}").contains("cargo xtask repro absent"),
        "{err:#}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A member with three realisations a case, as `repro --seeds 3` writes it (`LABEL #k`
/// rows with `file_case` and `realisation`).
fn member_with_realisations(
    dir: &Path,
    name: &str,
    particles: u64,
    gap_b: [f64; 3],
    gap_nk: [f64; 3],
) {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("run.toml"), "scale = \"paper\"\n").unwrap();
    let gap: Vec<f64> = gap_b.iter().chain(&gap_nk).copied().collect();
    let mut frame = df!(
        "case" => ["B #1", "B #2", "B #3", "NK #1", "NK #2", "NK #3"],
        "file_case" => ["B", "B", "B", "NK", "NK", "NK"],
        "realisation" => [1u64, 2, 3, 1, 2, 3],
        "gap_depth" => gap,
        "gap_width_au" => [3.5; 6],
        "mean_multiplier_away" => [0.27, 0.27, 0.27, 0.06, 0.06, 0.06],
        "mean_multiplier_wake" => [0.30; 6],
        "particles" => [particles; 6],
        "updates_per_particle_year" => [30.0; 6],
        "wake_contrast_9au" => [3.0, 3.1, 3.2, 3.2, 3.0, 3.1],
    )
    .unwrap();
    ParquetWriter::new(std::fs::File::create(d.join(format!("{name}.parquet"))).unwrap())
        .finish(&mut frame)
        .unwrap();
}

#[test]
fn a_member_with_several_realisations_enters_as_its_mean_and_paired_scatter() {
    let dir = std::env::temp_dir().join(format!(
        "sph-av-test-resolution-seeds-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    // Gap depth: B 0.49, 0.50, 0.51 (mean 0.50, sd 0.01, s.e. 0.01/√3 = 0.0058); NK 0.52,
    // 0.53, 0.54: the paired differences are −0.03 each, no scatter, so the 95 % interval
    // excludes 0 and B − NK > 0 is "reversed".
    member_with_realisations(&dir, "s1", 1000, [0.49, 0.50, 0.51], [0.52, 0.53, 0.54]);
    member(&dir, "n2", 2000, 0.49, 0.50, "paper");
    let opts = RunOptions {
        scale: Scale::Paper,
        out: Some(dir.join("out")),
        progress: false,
        ..Default::default()
    };
    let md = repro::resolution::repro(&study(&dir, &["s1", "n2"]), &root(), &opts).unwrap();
    assert!(
        md.contains("| quantity | case | N = 1000 (s1, 3 realisations) | N = 2000 (n2) |"),
        "{md}"
    );
    // s.e. of (0.49, 0.50, 0.51): sd 0.01, over √3 = 0.0058, written to its one digit.
    assert!(
        md.contains("| gap depth Σ/Σ₀ at R_p | B | 0.500 ± 0.006 | 0.4900 |"),
        "{md}"
    );
    assert!(
        md.contains("- gap depth Σ/Σ₀ at R_p: -0.0300 ± 0 (N = 1000, reversed), -0.0100 (N = 2000): keeps its sign"),
        "{md}"
    );
    // Wake: B − NK paired −0.2, +0.1, +0.1: mean 0 up to round-off, within the scatter at
    // N = 1000.
    assert!(md.contains("(N = 1000, within the scatter)"), "{md}");
    // The table keeps the mean, its standard error and the number of realisations.
    let frame = ParquetReader::new(std::fs::File::open(dir.join("out/study.parquet")).unwrap())
        .finish()
        .unwrap();
    let realisations: Vec<u64> = frame
        .column("realisations")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert!(realisations.iter().all(|&n| n == 3 || n == 1));
    assert_eq!(
        realisations.iter().filter(|&&n| n == 3).count(),
        realisations.len() / 2
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `[study.calibration]`: each case's gap floor beside Kanagawa et al. (2015)'s depth with
/// α_SS from the calibration table's row, as measured and scaled to the member's h at R_p.
#[test]
fn the_calibration_sets_kanagawas_depth_beside_the_gap_floor() {
    let dir =
        std::env::temp_dir().join(format!("sph-av-test-resolution-kan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (name, particles) in [("n1", 1000u64), ("n2", 2000)] {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("run.toml"), "scale = \"paper\"\n").unwrap();
        // n2 ran B alone: NK, calibrated, has no row there.
        let cases = if name == "n1" { 2 } else { 1 };
        let mut frame = df!(
            "case" => &["B", "NK"][..cases],
            "gap_depth" => &[0.5, 0.5][..cases],
            "gap_floor" => &[0.30, 0.25][..cases],
            "smoothing_length_at_orbit_au" => &[0.2, 0.2][..cases],
            "particles" => &[particles, particles][..cases],
        )
        .unwrap();
        ParquetWriter::new(std::fs::File::create(d.join(format!("{name}.parquet"))).unwrap())
            .finish(&mut frame)
            .unwrap();
        // The member's experiment file: the study reads q and H/R from it.
        std::fs::create_dir_all(dir.join("experiments")).unwrap();
        std::fs::copy(
            root().join("experiments/fig5.toml"),
            dir.join(format!("experiments/{name}.toml")),
        )
        .unwrap();
    }
    // The calibration: B's ring α_SS 4e-3 at h̄ = 0.1 au, NK's 0 (no viscosity measured).
    std::fs::create_dir_all(dir.join("ring")).unwrap();
    let mut ring = df!(
        "case" => ["α=1.0 B", "α=1.0 NK"],
        "alpha_ss" => [4e-3, -2e-5],
        "mean_smoothing_length_au" => [0.1, 0.1],
    )
    .unwrap();
    ParquetWriter::new(std::fs::File::create(dir.join("ring/ring.parquet")).unwrap())
        .finish(&mut ring)
        .unwrap();
    let file = study(&dir, &["n1", "n2"]);
    let mut text = std::fs::read_to_string(&file).unwrap();
    text.push_str(
        "[study.calibration]\ntable = \"ring\"\nrows = { B = \"α=1.0 B\", NK = \"α=1.0 NK\" }\n",
    );
    std::fs::write(&file, text).unwrap();
    let opts = RunOptions {
        scale: Scale::Paper,
        out: Some(dir.join("out")),
        progress: false,
        ..Default::default()
    };
    let md = repro::resolution::repro(&file, &dir, &opts).unwrap();
    // q = 1 M_J / 1 M_sun, H/R = 0.0199 at 10 au and 10 K: K = q² (H/R)⁻⁵ / α.
    let exp = repro::planet_disc::PlanetExperiment::parse(
        &std::fs::read_to_string(root().join("experiments/fig5.toml")).unwrap(),
        &root().join("experiments/fig5.toml"),
    )
    .unwrap();
    let q = exp.planet_mass_and_hill_radius().0;
    let hr = repro::planet_disc::aspect_ratio_at_orbit(&exp);
    let depth = |alpha: f64| 1.0 / (1.0 + 0.04 * q * q * hr.powi(-5) / alpha);
    let row = format!(
        "| B | α=1.0 B | 4.000e-3 | 0.1000 | 1000 | {q:.3e} | {hr:.4} | 0.2000 | 8.000e-3 | 0.300 | {:.2e} | {:.2e} |",
        depth(4e-3),
        depth(8e-3)
    );
    assert!(md.contains(&row), "{row}\n{md}");
    // NK's ring measured no viscosity: no estimate.
    assert!(md.contains("| NK | α=1.0 NK | -2.000e-5 |"), "{md}");
    assert!(md.contains("| 0.250 | — | — |"), "{md}");
    // A case a member did not run is left out of that member's rows, not written as NaN.
    assert!(
        !md.contains("| NK | α=1.0 NK | -2.000e-5 | 0.1000 | 2000 |"),
        "{md}"
    );
    assert!(!md.contains("NaN"), "{md}");
    assert!(dir.join("out/gap_profiles.png").exists() && dir.join("out/against_n.svg").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

//! Table 1 at CI scale: the convergence zone's construction, physics that must hold, and an
//! insta snapshot of our numbers (the markdown rounds to 3 decimals).

use repro::Scale;
use repro::runner::RunOptions;
use repro::switch_values::{add_convergence, repro, zone_members};
use sph_core::Vector;

mod common;
use common::root;

#[test]
fn convergence_zone_points_at_its_centre_and_peaks_at_the_amplitude() {
    let pos: Vec<Vector<2>> = (0..400)
        .map(|k| Vector::<2>::new((k % 20) as f64 * 0.1 + 9.0, (k / 20) as f64 * 0.1))
        .collect();
    let vel0: Vec<Vector<2>> = pos
        .iter()
        .map(|x| Vector::<2>::new(-x[1], x[0]) / x.norm().powf(1.5))
        .collect();
    let mut vel = vel0.clone();
    let (c, members) = zone_members(&pos, [10.0, 1.0], 50);
    assert_eq!(members.len(), 50);
    assert!(!members.contains(&c));
    add_convergence(&pos, &mut vel, c, &members, 0.05);
    let speed = vel0[c].norm();
    let mut largest: f64 = 0.0;
    for &j in &members {
        let dv = vel[j] - vel0[j];
        let towards = (pos[c] - pos[j]).normalize();
        // Parallel to the direction to the centre, to round-off.
        assert!((dv.normalize() - towards).norm() < 1e-12);
        largest = largest.max(dv.norm());
    }
    assert!(
        (largest - 0.05 * speed).abs() < 1e-15,
        "largest {largest}, expected {}",
        0.05 * speed
    );
    assert_eq!(vel[c], vel0[c]);
}

#[test]
fn table1_at_ci_scale() {
    let out = std::env::temp_dir().join(format!("sph-av-test-table1-{}", std::process::id()));
    let opts = RunOptions {
        scale: Scale::Ci,
        threads: None,
        seed: None,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let (md, res) = repro(&root().join("experiments/table1.toml"), &root(), &opts).unwrap();
    for f in [
        "table1.csv",
        "table1.parquet",
        "table1.md",
        "robustness.csv",
        "robustness.parquet",
        "run.toml",
    ] {
        assert!(out.join(f).exists(), "{f} was not written");
    }
    // The random ring and the settled one (the star may take a few of its tail).
    common::assert_snapshots(&out.join("snapshots"), 2, 3900..=4000);
    let region = |disc: &str, region: &str| {
        res.regions
            .iter()
            .find(|r| r.disc == disc && r.region == region)
            .unwrap()
    };
    // Exact Keplerian velocities: NK is exactly zero (r·v = 0, v²r = GM to round-off).
    assert_eq!(region("random", "disk").nk.mean, 0.0);
    // A stronger convergence is never less anomalous to NK.
    for disc in ["random", "settled"] {
        let nk: Vec<f64> = res
            .robustness
            .iter()
            .filter(|r| r.sweep == "amplitude" && r.disc == disc)
            .map(|r| r.nk_conv)
            .collect();
        assert!(
            nk.windows(2).all(|w| w[0] <= w[1]),
            "{disc}: NK in the zone not monotone in amplitude: {nk:?}"
        );
    }
    // The settling ring's B scales both AV terms (Eq. 2): B < 1 on its pairs, so β μ² at
    // full strength would dissipate more; both terms do some of the work.
    let d = res.settle_dissipation;
    assert!(d.linear > 0.0 && d.quadratic > 0.0, "{d:?}");
    assert!(d.unswitched_over_switched() > 1.0, "{d:?}");
    insta::assert_snapshot!("table1_ci", md);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn figures_1_and_4_at_ci_scale() {
    for (name, files) in [
        (
            "fig1",
            [
                "fig1.png",
                "fig1.svg",
                "fig1_absolute_speed.png",
                "fig1_absolute_speed.svg",
            ],
        ),
        (
            "fig4",
            [
                "fig4.png",
                "fig4.svg",
                "fig4_absolute_speed.png",
                "fig4_absolute_speed.svg",
            ],
        ),
    ] {
        let out = std::env::temp_dir().join(format!("sph-av-test-{name}-{}", std::process::id()));
        let opts = RunOptions {
            scale: Scale::Ci,
            threads: None,
            seed: None,
            out: Some(out.clone()),
            progress: false,
            ..Default::default()
        };
        repro::switch_values::map::repro(
            &root().join(format!("experiments/{name}.toml")),
            &root(),
            &opts,
        )
        .unwrap();
        for f in files {
            let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{name}: {f} missing or empty");
        }
        common::assert_snapshots(&out.join("snapshots"), 1, 3900..=4000);
        let _ = std::fs::remove_dir_all(&out);
    }
}

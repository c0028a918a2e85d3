//! The Keplerian ring (Cullen & Dehnen 2010, Sect. 4.3) end to end at CI scale: the files,
//! what must hold whatever the numbers, and an insta snapshot of the table.

use repro::Scale;
use repro::report::significant;
use repro::runner::RunOptions;
use std::path::Path;

mod common;
use common::root;

#[test]
fn keplerian_ring_at_ci_scale() {
    let out = std::env::temp_dir().join(format!("sph-av-test-kring-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let file = root().join("experiments/keplerian_ring.toml");
    let (md, results) = repro::keplerian_ring::repro(&file, &root(), &opts).unwrap();
    for f in [
        "keplerian_ring.csv",
        "keplerian_ring.parquet",
        "keplerian_ring.md",
        "timeseries.csv",
        "timeseries.parquet",
        "particles.png",
        "particles.svg",
        "outside.png",
        "outside.svg",
        "run.toml",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} was not written"));
        assert!(meta.len() > 100, "{f} is nearly empty");
    }
    common::assert_snapshots(&out.join("snapshots"), results.len(), 1..=1500);
    assert!(md.contains("| CD10 α only |"));
    let find = |l: &str| results.iter().find(|r| r.label == l).unwrap();
    let end = |l: &str| *find(l).outside_fraction.last().unwrap();
    // Without AV a cold ring stays on its circles: no mass leaves the annulus, and the
    // radial velocities are those pressure gives, of order c/v_K = 1e-3 at most.
    assert_eq!(end("α=0 (no AV)"), 0.0);
    assert!(find("α=0 (no AV)").break_orbits.is_none());
    let disp = *find("α=0 (no AV)").radial_dispersion.last().unwrap();
    assert!(disp < 1e-3, "no-AV radial dispersion {disp}");
    // AV in the shear spreads the ring: at least as much leaves with any method.
    for r in &results {
        assert!(*r.outside_fraction.last().unwrap() >= 0.0, "{}", r.label);
    }
    // The quadratic term with β = 2 acts on every approaching pair where the switch leaves it
    // at full strength (no switch, `α only`); reconstruction (which also removes the linear
    // part of v_ij from μ_ij) and Eq. (2) (β scaled with α) both take most of it away: less
    // than half of what the standard AV loses.
    assert!(end("None") > 0.02, "standard AV loses {}", end("None"));
    assert!(
        end("Rec") < 0.5 * end("None"),
        "Rec {} vs None {}",
        end("Rec"),
        end("None")
    );
    assert!(
        end("CD10") < 0.5 * end("CD10 α only"),
        "CD10 {} vs CD10 α only {}",
        end("CD10"),
        end("CD10 α only")
    );
    // The dissipation split: none without AV; the unswitched quadratic term is the run's
    // where nothing scales β (f = 1, or `α only`), and more where Eq. (2) scales it by f < 1.
    let split = |l: &str| find(l).dissipation;
    assert_eq!(
        split("α=0 (no AV)").linear + split("α=0 (no AV)").quadratic,
        0.0
    );
    for l in ["None", "LP10", "CD10 α only"] {
        assert_eq!(split(l).quadratic, split(l).quadratic_unswitched, "{l}");
        assert!(split(l).quadratic > 0.0, "{l}");
    }
    for l in ["B", "NK", "CD10"] {
        assert!(
            split(l).quadratic < split(l).quadratic_unswitched,
            "{l}: {:?}",
            split(l)
        );
    }
    for l in ["B", "CD10"] {
        assert!(
            split(l).unswitched_over_switched() > 1.5,
            "{l}: {:?}",
            split(l)
        );
    }

    // Snapshot of our numbers, 3 significant digits (wall times excluded).
    let mut snap = String::from(
        "case,outside_end,break_orbits,radial_dispersion_end,mean_f,quadratic_share,unswitched_over_run,updates\n",
    );
    for r in &results {
        let mean_f = r.mean_multiplier.iter().sum::<f64>() / r.mean_multiplier.len() as f64;
        snap.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.label,
            significant(*r.outside_fraction.last().unwrap(), 3),
            r.break_orbits
                .map_or("none".to_owned(), |t| format!("{t:.2}")),
            significant(*r.radial_dispersion.last().unwrap(), 3),
            significant(mean_f, 3),
            significant(r.dissipation.quadratic_share(), 3),
            significant(r.dissipation.unswitched_over_switched(), 3),
            r.particle_updates
        ));
    }
    insta::assert_snapshot!("keplerian_ring_ci", snap);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_bad_annulus_is_refused_with_the_file_the_key_and_the_range() {
    let text = std::fs::read_to_string(root().join("experiments/keplerian_ring.toml")).unwrap();
    let bad = text.replace("annulus = [5.0, 15.0]", "annulus = [6.0, 15.0]");
    assert_ne!(bad, text);
    let err = repro::keplerian_ring::KeplerianRingExperiment::parse(&bad, Path::new("kr.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("kr.toml")
            && err.contains("diagnostics.annulus")
            && err.contains("initial ring"),
        "{err}"
    );
}

//! Figure 2 and the period test end to end at CI scale: the files, what must hold whatever
//! the numbers, and an insta snapshot of the period table.

use repro::Scale;
use repro::report::significant;
use repro::runner::RunOptions;

mod common;
use common::root;

#[test]
fn fig2_at_ci_scale() {
    let out = std::env::temp_dir().join(format!("sph-av-test-fig2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let (md, runs) =
        repro::periodicity::repro(&root().join("experiments/fig2.toml"), &root(), &opts).unwrap();
    for f in [
        "fig2.png",
        "fig2.svg",
        "period_ratio.png",
        "period_ratio.svg",
        "periods.csv",
        "periods.parquet",
        "periods.md",
        "run.toml",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} was not written"));
        assert!(meta.len() > 100, "{f} is nearly empty");
    }
    // The final disc at both particle numbers (the star accretes from the inner edge).
    assert!(out.join("snapshots/N3000.parquet").exists());
    assert!(out.join("snapshots/N1500.parquet").exists());
    common::assert_snapshots(&out.join("snapshots"), 2, 1000..=3000);
    assert!(md.contains("| 1–2 |"));
    assert_eq!(runs.len(), 2);
    for run in &runs {
        // The three particles of the figure are tracked and recorded at every one of their
        // steps; block steps give the inner one more samples than the outer one.
        let fig: Vec<_> = run.tracked.iter().filter(|t| t.in_figure).collect();
        assert_eq!(fig.len(), 3);
        assert!(fig[0].times_years.len() > fig[2].times_years.len());
        for t in &run.tracked {
            assert!(t.multiplier.iter().all(|&b| (0.0..=1.0).contains(&b)));
            assert!(t.times_years.windows(2).all(|w| w[0] < w[1]));
            if let Some(p) = t.period_years {
                // Inside the searched band: 1/10 orbit up to 2/3 of the analysed span.
                assert!(p >= t.orbital_period_years / 10.0 * 0.999);
                assert!(p <= 3.0 / 1.5 * 1.001);
            }
        }
    }
    let mut snap = String::from("particles,id,mean_radius,ratio\n");
    for run in &runs {
        for t in run.tracked.iter().take(40) {
            snap.push_str(&format!(
                "{},{},{},{}\n",
                run.particles,
                t.id,
                significant(t.mean_radius, 4),
                t.period_years.map_or("none".into(), |p| significant(
                    p / t.orbital_period_years,
                    4
                ))
            ));
        }
    }
    insta::assert_snapshot!("fig2_ci", snap);
}

//! Table 2 end to end at CI scale: every output file, physical orderings that must hold
//! whatever the numbers, an insta snapshot of our own numbers, and determinism across
//! thread counts.

use repro::Scale;
use repro::report::significant;
use repro::ring_spreading;
use repro::ring_spreading::repro_ring;
use repro::ring_spreading::run_case;
use repro::runner::{RunOptions, with_threads};
use std::path::Path;

mod common;
use common::{root, scratch};

#[test]
fn table2_at_ci_scale() {
    let out = scratch("table2");
    let opts = RunOptions {
        scale: Scale::Ci,
        threads: None,
        seed: None,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let outcome = repro_ring(&root().join("experiments/table2.toml"), &root(), &opts).unwrap();
    for f in [
        "table2.csv",
        "table2.parquet",
        "table2.md",
        "sigma_max.png",
        "sigma_max.svg",
        "profiles.png",
        "profiles.svg",
        "run.toml",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} was not written"));
        assert!(meta.len() > 100, "{f} is nearly empty");
    }
    // One snapshot per case, every particle (the ring accretes none).
    common::assert_snapshots(&out.join("snapshots"), 14, 4000..=4000);
    let r = &outcome.results;
    let find = |alpha: f64, switch: &str| {
        r.iter()
            .find(|c| {
                (c.alpha - alpha).abs() < 1e-9 && c.switch == switch && !c.av_only_where_converging
            })
            .unwrap()
    };
    // Physics that holds whatever the magnitudes: more α, more spreading.
    let growth: Vec<f64> = [0.0, 0.1, 0.5, 1.0]
        .iter()
        .map(|&a| find(a, "None").variance_growth)
        .collect();
    assert!(
        growth.windows(2).all(|w| w[0] < w[1]),
        "variance growth not increasing with α: {growth:?}"
    );
    // NK is exactly 0 on the exact Keplerian start and AV stays off: the ring spreads no more
    // than without AV (to the integrator's noise floor).
    let nk = find(1.0, "NK").variance_growth;
    assert!(
        nk <= growth[0] + 0.05,
        "NK spreads: {nk} against α = 0: {}",
        growth[0]
    );
    // Every switch, and the reconstruction, spreads the ring less than α = 1 without a switch.
    for s in ["B", "TDV", "NK", "CD10", "SPHENIX", "G2", "Rec"] {
        assert!(
            find(1.0, s).variance_growth < growth[3],
            "{s} spreads more than no switch"
        );
    }

    // The disc form adds the linear term of receding pairs to that of approaching ones: in a
    // shear flow about as many pairs recede as approach, so the ring spreads faster than
    // with AV on approaching pairs alone (Murray 1996: ν = α c h/8 for every pair in 2D,
    // against our K ≈ 17.6 on approaching pairs, a ratio of 2.2 at the paper's scale).
    let ratio = find(1.0, "LP10").effective_viscosity / find(1.0, "None").effective_viscosity;
    assert!(
        ratio > 1.3,
        "disc form against approaching pairs only: ν ratio {ratio}"
    );

    // run.toml records, per case, which criterion set each particle step: one criterion
    // per update, shares adding to 100 %.
    let record: repro::runner::RunRecord =
        toml::from_str(&std::fs::read_to_string(out.join("run.toml")).unwrap()).unwrap();
    assert_eq!(record.case.len(), r.len());
    for c in &record.case {
        assert_eq!(c.step_criteria.steps(), c.particle_updates, "{}", c.label);
        let p = c.step_criteria_percent;
        let total = p.courant + p.acceleration + p.orbit_fraction + p.dt_max;
        assert!((total - 100.0).abs() < 1e-9, "{}: {total} %", c.label);
    }

    // Snapshot of our numbers, 4 significant digits (wall times excluded).
    let mut snap = String::from(
        "case,alpha,switch,gate,delta_sigma_pct,trend_pct,variance_growth_pct,nu_eff,mean_f,steps,updates\n",
    );
    for c in r {
        let mean_f = c.mean_multiplier.iter().sum::<f64>() / c.mean_multiplier.len() as f64;
        snap.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            c.label,
            c.alpha,
            c.switch,
            c.av_only_where_converging,
            significant(c.delta_sigma, 4),
            significant(c.delta_sigma_trend, 4),
            significant(c.variance_growth, 4),
            significant(c.effective_viscosity, 4),
            significant(mean_f, 4),
            c.stats.substeps,
            c.stats.particle_updates
        ));
    }
    insta::assert_snapshot!("table2_ci", snap);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn one_and_two_threads_give_bit_identical_numbers() {
    let exp = ring_spreading::load_ring(&root().join("experiments/table2.toml"))
        .unwrap()
        .at_scale(Scale::Ci);
    let mut exp = exp;
    exp.physics.duration_years = 5.0;
    let case = exp
        .cases
        .iter()
        .find(|c| c.switch.label() == "CD10")
        .unwrap()
        .clone();
    let bar = indicatif::ProgressBar::hidden();
    let one = with_threads(Some(1), || run_case(&exp, &case, 7, &bar).unwrap()).unwrap();
    let two = with_threads(Some(2), || run_case(&exp, &case, 7, &bar).unwrap()).unwrap();
    assert_eq!(one.sigma_max, two.sigma_max);
    assert_eq!(one.radial_variance, two.radial_variance);
    assert_eq!(one.mean_multiplier, two.mean_multiplier);
    assert_eq!(one.stats.particle_updates, two.stats.particle_updates);
    assert_eq!(
        one.stats.av_dissipated.to_bits(),
        two.stats.av_dissipated.to_bits()
    );
}

fn parse_err(text: &str) -> String {
    ring_spreading::parse_ring(text, Path::new("experiments/bad.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_experiment_files_name_the_file_the_key_and_the_range() {
    let good = std::fs::read_to_string(root().join("experiments/table2.toml")).unwrap();
    assert!(ring_spreading::parse_ring(&good, Path::new("experiments/table2.toml")).is_ok());

    let typo = good.replace("total_mass = 0.1", "totl_mass = 0.1");
    let e = parse_err(&typo);
    assert!(
        e.contains("experiments/bad.toml") && e.contains("totl_mass"),
        "{e}"
    );

    let negative = good.replace("width = 1.0", "width = -1.0");
    let e = parse_err(&negative);
    assert!(e.contains("ring.width") && e.contains("allowed"), "{e}");

    let no_neighbours = good.replace("neighbours = 50.0", "neighbours = 0.0");
    let e = parse_err(&no_neighbours);
    assert!(
        e.contains("numerics.neighbours") && e.contains("[2, 1000]"),
        "{e}"
    );

    let eps = good.replace("epsilon = 0.03", "epsilon = 1.5");
    let e = parse_err(&eps);
    assert!(
        e.contains("case[6].switch.epsilon") && e.contains("(0, 1)"),
        "{e}"
    );

    let unknown_switch = good.replace("kind = \"tdv\"", "kind = \"tvd\"");
    let e = parse_err(&unknown_switch);
    assert!(e.contains("tvd"), "{e}");
}

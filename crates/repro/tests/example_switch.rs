//! The worked example of `docs/adding-a-switch.md` at CI scale, so that the guide cannot rot:
//! its two experiment files are Table 2's and Table 3's but for the cases, they run, and the
//! new switch does what the guide says it does.

use repro::Scale;
use repro::ring_spreading::repro_ring;
use repro::runner::RunOptions;

mod common;
use common::{root, scratch};

/// A file's TOML without `[experiment]` and the cases: the part that must be the model's.
fn settings(name: &str) -> toml::Table {
    let text = std::fs::read_to_string(root().join("experiments").join(name)).unwrap();
    let mut table: toml::Table = toml::from_str(&text).unwrap();
    table.remove("experiment");
    table.remove("case");
    table
}

#[test]
fn the_example_files_are_table2_and_table3_but_for_their_cases() {
    assert_eq!(settings("example_switch.toml"), settings("table2.toml"));
    assert_eq!(
        settings("example_switch_table3.toml"),
        settings("table3.toml")
    );
}

/// On Table 2's Keplerian ring ∇·v = 0, so what B reads as compression is mostly the kernel
/// estimate's error; the exact gradient has almost none: B-exact's mean multiplier and ν_eff
/// are below B's, which are below no switch's.
#[test]
fn the_example_switch_runs_on_table2s_ring_below_b() {
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(scratch("example-switch")),
        progress: false,
        ..Default::default()
    };
    let outcome = repro_ring(
        &root().join("experiments/example_switch.toml"),
        &root(),
        &opts,
    )
    .unwrap();
    let row = |switch: &str| {
        outcome
            .results
            .iter()
            .find(|c| c.switch == switch)
            .unwrap_or_else(|| panic!("no row of {switch}"))
    };
    let (none, b, exact) = (row("None"), row("B"), row("B-exact"));
    let mean_f = |c: &repro::ring_spreading::RingCaseResult| {
        c.mean_multiplier.iter().sum::<f64>() / c.mean_multiplier.len() as f64
    };
    assert!(
        mean_f(exact) < mean_f(b) && mean_f(b) < mean_f(none),
        "mean f: B-exact {}, B {}, None {}",
        mean_f(exact),
        mean_f(b),
        mean_f(none)
    );
    assert!(
        exact.effective_viscosity < b.effective_viscosity
            && b.effective_viscosity < none.effective_viscosity,
        "ν_eff: B-exact {:e}, B {:e}, None {:e}",
        exact.effective_viscosity,
        b.effective_viscosity,
        none.effective_viscosity
    );
    assert!(
        outcome
            .markdown
            .contains("| 1.0 | B-exact | no | — (ours) |")
    );
}

/// Table 3's rings, without and with pressure: a row per case, every alignment a percentage.
#[test]
fn the_example_switch_runs_on_table3s_rings() {
    let out = scratch("example-switch-table3");
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let md = repro::alignments::repro(
        &root().join("experiments/example_switch_table3.toml"),
        &root(),
        &opts,
    )
    .unwrap();
    assert!(md.contains("B-exact"), "{md}");
    let file = std::fs::File::open(out.join("example_switch_table3.parquet")).unwrap();
    use polars::prelude::SerReader;
    let frame = polars::prelude::ParquetReader::new(file).finish().unwrap();
    assert_eq!(frame.height(), 6);
    let prograde = frame.column("prograde_pct").unwrap().f64().unwrap();
    assert!(
        (0..prograde.len()).all(|i| prograde.get(i).is_some_and(|p| (0.0..=100.0).contains(&p)))
    );
}

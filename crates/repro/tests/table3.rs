//! Table 3 and Figure 3 end to end at CI scale: every output file, what must hold whatever
//! the numbers, an insta snapshot of our own numbers, and the run cache (a case run once is
//! reused, bit for bit, by the next experiment).

use repro::Scale;
use repro::report::significant;
use repro::runner::RunOptions;

mod common;
use common::{root, scratch};

fn column(frame: &polars::prelude::DataFrame, name: &str) -> Vec<f64> {
    let ca = frame.column(name).unwrap().f64().unwrap();
    (0..ca.len())
        .map(|i| ca.get(i).unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn table3_at_ci_scale() {
    let out = scratch("table3");
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let md =
        repro::alignments::repro(&root().join("experiments/table3.toml"), &root(), &opts).unwrap();
    for f in [
        "table3.csv",
        "table3.parquet",
        "table3.md",
        "alignment_timeseries.csv",
        "alignment_timeseries.parquet",
        "excess_vs_time.png",
        "excess_vs_time.svg",
        "run.toml",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} was not written"));
        assert!(meta.len() > 100, "{f} is nearly empty");
    }
    common::assert_snapshots(&out.join("snapshots"), 24, 4000..=4000);
    assert!(md.contains("| 1.0 | yes | NK |"));
    let file = std::fs::File::open(out.join("table3.parquet")).unwrap();
    use polars::prelude::SerReader;
    let frame = polars::prelude::ParquetReader::new(file).finish().unwrap();
    assert_eq!(frame.height(), 24);
    let (p0, m0) = (
        column(&frame, "initial_prograde_pct"),
        column(&frame, "initial_retrograde_pct"),
    );
    // Every case starts from the same random ring, which has no preferred direction: with
    // 4000 particles a class of ~20 % has a binomial spread of ~0.6 points, and groups
    // share particles, so |δA+ − δA−| < 3 points is a ~4σ bound.
    assert!(p0.iter().all(|&p| p == p0[0]) && m0.iter().all(|&m| m == m0[0]));
    assert!(
        (p0[0] - m0[0]).abs() < 3.0,
        "initial {} vs {}",
        p0[0],
        m0[0]
    );
    let (p, m) = (
        column(&frame, "prograde_pct"),
        column(&frame, "retrograde_pct"),
    );
    for (&a, &b) in p.iter().zip(&m) {
        assert!((0.0..=100.0).contains(&a) && (0.0..=100.0).contains(&b));
    }
    // Without AV nothing but the star's shear acts (no pressure) and NK keeps AV off: the
    // two runs are the same simulation, so their alignments agree exactly.
    let cases = frame.column("case").unwrap().str().unwrap();
    let label: Vec<String> = (0..cases.len())
        .map(|i| cases.get(i).unwrap().to_owned())
        .collect();
    let row = |l: &str| label.iter().position(|x| x == l).unwrap();
    assert_eq!(p[row("α=0.0 None")], p[row("α=1.0 NK")]);
    assert_eq!(m[row("α=0.0 None")], m[row("α=1.0 NK")]);

    // Snapshot, 4 significant digits (wall times excluded).
    let mut snap = String::from("case,prograde,retrograde,prograde_nbr_only,retrograde_nbr_only\n");
    let (p1, m1) = (
        column(&frame, "prograde_pct_neighbours_only"),
        column(&frame, "retrograde_pct_neighbours_only"),
    );
    for k in 0..frame.height() {
        snap.push_str(&format!(
            "{},{},{},{},{}\n",
            label[k],
            significant(p[k], 4),
            significant(m[k], 4),
            significant(p1[k], 4),
            significant(m1[k], 4)
        ));
    }
    snap.push_str(&format!(
        "initial,{},{}\n",
        significant(p0[0], 4),
        significant(m0[0], 4)
    ));
    insta::assert_snapshot!("table3_ci", snap);
}

/// Figure 3's case is a Table 3 row: run after Table 3 with the same cache, it is not run
/// again, and the whole-ring percentages it reports are Table 3's.
#[test]
fn fig3_reuses_the_table3_run() {
    let out = scratch("fig3");
    let label = "α=1.0 None, pressure".to_owned();
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.join("table3")),
        progress: false,
        cases: Some(vec![label.clone()]),
        ..Default::default()
    };
    let md3 =
        repro::alignments::repro(&root().join("experiments/table3.toml"), &root(), &opts).unwrap();
    let opts = RunOptions {
        out: Some(out.join("fig3")),
        ..opts
    };
    let md = repro::alignments::repro_map(&root().join("experiments/fig3.toml"), &root(), &opts)
        .unwrap();
    for f in ["fig3.png", "fig3.svg", "fig3.md"] {
        assert!(out.join("fig3").join(f).exists(), "{f} was not written");
    }
    // The table row "| 1.0 | yes | None | 35 | x | 11 | y | ..." and the map's
    // "| whole ring, particle in its group | N | x | y | ..." must carry the same x and y.
    let row = md3
        .lines()
        .find(|l| l.starts_with("| 1.0 | yes | None |"))
        .unwrap();
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let whole = md
        .lines()
        .find(|l| l.contains("whole ring, particle in its group"))
        .unwrap();
    let wcells: Vec<&str> = whole.split('|').map(str::trim).collect();
    assert_eq!((cells[5], cells[7]), (wcells[3], wcells[4]));
    let run = std::fs::read_to_string(out.join("fig3/run.toml")).unwrap();
    let run3 = std::fs::read_to_string(out.join("table3/run.toml")).unwrap();
    let wall = |t: &str| {
        t.lines()
            .find(|l| l.starts_with("wall_seconds"))
            .map(str::to_owned)
    };
    // The case's own wall time is the cached one: the run was not repeated.
    assert_eq!(wall(&run), wall(&run3));
    assert!(wall(&run).is_some());
}

/// Selecting a label no case has is an error that lists the cases.
#[test]
fn an_unknown_case_label_is_refused_with_the_known_ones() {
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(scratch("badcase")),
        progress: false,
        cases: Some(vec!["α=9 nothing".into()]),
        ..Default::default()
    };
    let err = repro::alignments::repro(&root().join("experiments/table3.toml"), &root(), &opts)
        .unwrap_err()
        .to_string();
    assert!(err.contains("table3.toml") && err.contains("α=9 nothing") && err.contains("α=1.0 NK"));
}

/// `--resume` completes a table across invocations: the rows an earlier run left in the
/// directory, and those of a partial run elsewhere (`--merge DIR`), are read back, not run,
/// and the finished table equals one made in one go (bit for bit: the Parquet files keep
/// every digit). A directory holding a run with another seed is refused.
#[test]
fn a_resumed_table_equals_one_made_in_one_go() {
    let dir = scratch("resume");
    let file = root().join("experiments/table3.toml");
    let labels = |l: &[&str]| Some(l.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let first = RunOptions {
        scale: Scale::Ci,
        out: Some(dir.join("resumed")),
        progress: false,
        cases: labels(&["α=0.0 None"]),
        ..Default::default()
    };
    repro::alignments::repro(&file, &root(), &first).unwrap();
    // A new cache each time: nothing is shared in memory between the invocations.
    let elsewhere = RunOptions {
        out: Some(dir.join("elsewhere")),
        cases: labels(&["α=1.0 B"]),
        cache: Default::default(),
        ..first.clone()
    };
    repro::alignments::repro(&file, &root(), &elsewhere).unwrap();
    let all = labels(&["α=0.0 None", "α=1.0 None", "α=1.0 B"]);
    let resumed = RunOptions {
        cases: all.clone(),
        resume: true,
        merge_from: vec![dir.join("elsewhere")],
        cache: Default::default(),
        ..first.clone()
    };
    let md_resumed = repro::alignments::repro(&file, &root(), &resumed).unwrap();
    let fresh = RunOptions {
        out: Some(dir.join("fresh")),
        cases: all,
        cache: Default::default(),
        ..first.clone()
    };
    let md_fresh = repro::alignments::repro(&file, &root(), &fresh).unwrap();

    let read = |sub: &str, name: &str| {
        use polars::prelude::SerReader;
        let f = std::fs::File::open(dir.join(sub).join(name)).unwrap();
        polars::prelude::ParquetReader::new(f).finish().unwrap()
    };
    let series = (
        read("resumed", "alignment_timeseries.parquet"),
        read("fresh", "alignment_timeseries.parquet"),
    );
    assert_eq!(series.0.height(), series.1.height());
    assert!(series.0.equals(&series.1));
    let tables = (
        read("resumed", "table3.parquet"),
        read("fresh", "table3.parquet"),
    );
    assert_eq!(tables.0.height(), 3);
    for name in [
        "prograde_pct",
        "retrograde_pct",
        "prograde_pct_neighbours_only",
    ] {
        assert_eq!(column(&tables.0, name), column(&tables.1, name), "{name}");
    }
    // The markdown differs only in the last cell of a row, the wall time (each line loses
    // what follows its last two bars).
    let strip = |md: &str| {
        md.lines()
            .map(|l| l.rsplit_once('|').map_or(l, |(a, _)| a).to_owned())
            .map(|l| l.rsplit_once('|').map_or(l.clone(), |(a, _)| a.to_owned()))
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&md_resumed), strip(&md_fresh));
    let record = std::fs::read_to_string(dir.join("resumed/run.toml")).unwrap();
    assert!(
        record.contains(r#"resumed_cases = ["α=0.0 None", "α=1.0 B"]"#),
        "{record}"
    );

    let other_seed = RunOptions {
        seed: Some(7),
        ..resumed
    };
    let err = repro::alignments::repro(&file, &root(), &other_seed)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("run.toml") && err.contains("cannot resume"),
        "{err}"
    );
}

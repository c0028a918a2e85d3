//! `--merge` for every kind: parts run as separate processes, merged, equal what one process
//! writes (wall times aside); a part of another file, scale, seed or build is refused.

use repro::Scale;
use repro::runner::RunOptions;
use std::path::{Path, PathBuf};

mod common;
use common::{root, scratch};

fn opts(out: &Path, cases: Option<&[&str]>, merge: &[PathBuf]) -> RunOptions {
    RunOptions {
        scale: Scale::Ci,
        out: Some(out.to_owned()),
        progress: false,
        cases: cases.map(|c| c.iter().map(|s| s.to_string()).collect()),
        merge_from: merge.to_vec(),
        ..Default::default()
    }
}

/// A CSV without one column (the wall time).
fn without(path: &Path, column: &str) -> polars::prelude::DataFrame {
    let reader = polars::prelude::CsvReadOptions::default()
        .try_into_reader_with_file_path(Some(path.to_owned()))
        .unwrap();
    let mut frame = polars::prelude::SerReader::finish(reader).unwrap();
    let _ = frame.drop_in_place(column).unwrap();
    frame
}

fn assert_same_but_wall(a: &Path, b: &Path) {
    let (x, y) = (without(a, "wall_time_s"), without(b, "wall_time_s"));
    assert!(
        x.equals_missing(&y),
        "{} and {} differ:\n{x}\n{y}",
        a.display(),
        b.display()
    );
}

#[test]
fn ring_cases_run_apart_and_merged_equal_one_run() {
    let file = root().join("experiments/table2.toml");
    let dir = scratch("ring");
    let labels = ["α=1.0 B", "α=1.0 NK"];
    let (p0, p1) = (dir.join("p0"), dir.join("p1"));
    repro::ring_spreading::repro_ring(&file, &root(), &opts(&p0, Some(&labels[..1]), &[])).unwrap();
    repro::ring_spreading::repro_ring(&file, &root(), &opts(&p1, Some(&labels[1..]), &[])).unwrap();
    let merged = repro::ring_spreading::repro_ring(
        &file,
        &root(),
        &opts(
            &dir.join("merged"),
            Some(&labels),
            &[p0.clone(), p1.clone()],
        ),
    )
    .unwrap();
    let single = repro::ring_spreading::repro_ring(
        &file,
        &root(),
        &opts(&dir.join("single"), Some(&labels), &[]),
    )
    .unwrap();
    assert_eq!(merged.results.len(), 2);
    assert_same_but_wall(
        &dir.join("merged/table2.csv"),
        &dir.join("single/table2.csv"),
    );
    for f in [
        "timeseries.csv",
        "profiles.png",
        "sigma_max.svg",
        "snapshots/__1_0_B.parquet",
    ] {
        assert_eq!(
            std::fs::read(dir.join("merged").join(f)).unwrap(),
            std::fs::read(dir.join("single").join(f)).unwrap(),
            "{f}"
        );
    }
    // The merge ran nothing: its cases' wall times are the parts'.
    assert_eq!(merged.results[0].wall_seconds.to_bits(), {
        let record: repro::runner::RunRecord =
            toml::from_str(&std::fs::read_to_string(p0.join("run.toml")).unwrap()).unwrap();
        record.case[0].wall_seconds.to_bits()
    });
    assert!(single.results[0].wall_seconds > 0.0);

    // Parts of another seed or scale are refused by name.
    let other_seed = RunOptions {
        seed: Some(7),
        ..opts(&dir.join("x"), Some(&labels), std::slice::from_ref(&p0))
    };
    let err = repro::ring_spreading::repro_ring(&file, &root(), &other_seed)
        .err()
        .unwrap();
    assert!(
        format!("{err:#}").contains("seed 20100415, this run's is 7"),
        "{err:#}"
    );
    let paper = RunOptions {
        scale: Scale::Paper,
        ..opts(&dir.join("x"), Some(&labels), std::slice::from_ref(&p0))
    };
    let err = repro::ring_spreading::repro_ring(&file, &root(), &paper)
        .err()
        .unwrap();
    assert!(
        format!("{err:#}").contains("run at scale `ci`, this run is at `paper`"),
        "{err:#}"
    );
    // A ring part of another build is refused (its cases carry no key of the arithmetic).
    let run_toml = std::fs::read_to_string(p0.join("run.toml")).unwrap();
    let commit = format!("git_commit = \"{}\"", repro::runner::git_commit());
    assert!(run_toml.contains(&commit), "{run_toml}");
    let built_elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&built_elsewhere).unwrap();
    std::fs::write(
        built_elsewhere.join("run.toml"),
        run_toml.replace(&commit, "git_commit = \"another build\""),
    )
    .unwrap();
    let err = repro::ring_spreading::repro_ring(
        &file,
        &root(),
        &opts(&dir.join("x"), Some(&labels), &[built_elsewhere]),
    )
    .err()
    .unwrap();
    assert!(
        format!("{err:#}").contains("made by build another build"),
        "{err:#}"
    );
    let other_file = root().join("experiments/table3.toml");
    let err = repro::alignments::repro(&other_file, &root(), &opts(&dir.join("x"), None, &[p0]))
        .err()
        .unwrap();
    assert!(
        format!("{err:#}").contains("a part of another experiment file"),
        "{err:#}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn planet_disc_cases_run_apart_and_merged_equal_one_run() {
    let file = root().join("experiments/fig5.toml");
    let dir = scratch("planet");
    let (p0, p1) = (dir.join("p0"), dir.join("p1"));
    repro::planet_disc::repro(&file, &root(), &opts(&p0, Some(&["B"]), &[])).unwrap();
    repro::planet_disc::repro(&file, &root(), &opts(&p1, Some(&["NK"]), &[])).unwrap();
    let both = ["B", "NK"];
    let (md, _) = repro::planet_disc::repro(
        &file,
        &root(),
        &opts(&dir.join("merged"), Some(&both), &[p0, p1]),
    )
    .unwrap();
    repro::planet_disc::repro(&file, &root(), &opts(&dir.join("single"), Some(&both), &[]))
        .unwrap();
    assert!(md.contains("| NK |"), "{md}");
    // The parts' records alone, their checkpoints and snapshots gone (as on a machine that
    // did not keep them), make the same folder: the maps come from the records' map files.
    let records_only: Vec<PathBuf> = ["p0", "p1"]
        .iter()
        .map(|p| {
            let kept = dir.join(format!("{p}_records"));
            std::fs::create_dir_all(&kept).unwrap();
            std::fs::copy(dir.join(p).join("run.toml"), kept.join("run.toml")).unwrap();
            repro::merge::copy_tree(&dir.join(p).join("records"), &kept.join("records")).unwrap();
            kept
        })
        .collect();
    repro::planet_disc::repro(
        &file,
        &root(),
        &opts(&dir.join("from_records"), Some(&both), &records_only),
    )
    .unwrap();
    for merged in ["merged", "from_records"] {
        assert_same_but_wall(
            &dir.join(merged).join("fig5.csv"),
            &dir.join("single/fig5.csv"),
        );
        // (fig5.md differs in its cost columns only: wall time, updates per second, resumes.)
        for f in ["fig5.png", "fig5.svg", "profiles.svg"] {
            assert_eq!(
                std::fs::read(dir.join(merged).join(f)).unwrap(),
                std::fs::read(dir.join("single").join(f)).unwrap(),
                "{merged}/{f}"
            );
        }
    }
    assert!(!dir.join("from_records/checkpoints/B.ckpt").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_kind_without_cases_merges_its_one_part() {
    let file = root().join("experiments/fig1.toml");
    let dir = scratch("whole");
    let part = dir.join("part");
    repro::switch_values::map::repro(&file, &root(), &opts(&part, None, &[])).unwrap();
    let o = opts(&dir.join("merged"), None, std::slice::from_ref(&part));
    repro::merge::merge_whole(&file, &dir.join("merged"), &o, 20100415, None).unwrap();
    for f in [
        "fig1.png",
        "fig1.svg",
        "run.toml",
        "snapshots/random.parquet",
    ] {
        assert_eq!(
            std::fs::read(dir.join("merged").join(f)).unwrap(),
            std::fs::read(part.join(f)).unwrap(),
            "{f}"
        );
    }
    let two = opts(&dir.join("merged"), None, &[part.clone(), part]);
    let err =
        repro::merge::merge_whole(&file, &dir.join("merged"), &two, 20100415, None).unwrap_err();
    assert!(
        err.to_string().contains("takes exactly one folder"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The cross-code ring at the CI scale: Phantom's initial state evolved by our 3D engine for
//! 1 % of an orbit at 10 au, and the checks `check` makes of the dumps a file names.

use repro::Scale;
use repro::cross_code::CrossCodeExperiment;
use repro::runner::RunOptions;

mod common;
use common::{root, scratch};

/// An experiment file of this kind run at the CI scale into a scratch folder: its markdown,
/// cases and terms, and the folder.
fn run_at_ci_scale(
    name: &str,
) -> (
    String,
    Vec<repro::cross_code::CrossResult>,
    Vec<repro::cross_code::TermComparison>,
    std::path::PathBuf,
) {
    let file = root().join(format!("experiments/{name}.toml"));
    let out = scratch(name);
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        threads: Some(2),
        ..RunOptions::default()
    };
    let (md, results, terms) = repro::cross_code::repro(&file, &root(), &opts).unwrap();
    (md, results, terms, out)
}

#[test]
fn the_ring_at_ci_scale() {
    let (md, results, terms, out) = run_at_ci_scale("cross_code_ring");
    assert_eq!(results.len(), 6);
    for r in &results {
        // Ours ends at 1 % of the compared dump's time (one orbit at 10 au).
        assert!(
            (r.ours.time / r.theirs.time - 0.01).abs() < 1e-12,
            "{}",
            r.label
        );
        // A ring set up in equilibrium (Keplerian with its pressure correction) keeps its
        // mass where it was over 1 % of an orbit: the mean radius to 1e-3 au and no
        // particle accreted (the nearest is 5 au from the 1 au accretion radius).
        assert!(
            (r.ours.mean_radius - 10.1).abs() < 0.01,
            "{}: {}",
            r.label,
            r.ours.mean_radius
        );
        assert_eq!(r.ours.accreted, 0, "{}", r.label);
        assert_eq!(r.ours.particles, 20_000);
    }
    // Phantom's two runs with AV lost particles to its star; their numbers sit beside ours.
    assert!(
        md.contains("| disc_viscosity = T, α = 1, β = 2 | Phantom | 198.7 | 32 |"),
        "{md}"
    );
    // Each case ran again with its step criteria halved, and Phantom's halved runs are read.
    for r in &results[..5] {
        assert!(
            r.ours_halved.is_some() && r.theirs_halved.is_some(),
            "{}",
            r.label
        );
    }
    assert!(
        md.contains("## The accelerations on the initial state"),
        "{md}"
    );
    // The accelerations on Phantom's initial state (independent of the scale: the initial
    // state is the same). In Phantom's terms ours are Phantom's on every particle, within
    // what the two codes' h solves allow ((D + 1) tolh); without AV too. The paper's Π_ij is
    // another equation: it differs by far more.
    assert_eq!(terms.len(), 10);
    // Our h on Phantom's particles is Phantom's, each converged to its tolerance (1e-4).
    let h = &terms[0];
    assert_eq!((h.term, h.particles), ("h", 20_000));
    assert!(
        h.worst < h.tolerance && (h.tolerance - 2e-4).abs() < 1e-15,
        "{h:?}"
    );
    for t in &terms[1..] {
        assert_eq!(t.particles, 20_000);
        assert!((t.tolerance - 4e-4).abs() < 1e-15);
        let phantoms = t.case.contains("Phantom's terms") || t.case.starts_with("no AV");
        match (phantoms, t.term) {
            (true, "pressure + AV") => assert!(t.worst < t.tolerance, "{t:?}"),
            // The AV alone is the difference of two whole accelerations and carries their
            // errors: it is measured against the whole (it nearly vanishes on a few
            // particles, where its own relative difference is large).
            (true, _) => assert!(
                t.p99 < t.tolerance && t.worst_of_total < t.tolerance,
                "{t:?}"
            ),
            (false, _) => assert!(t.median > 1e-2, "{t:?}"),
        }
        if phantoms {
            // The torque the term exerts on the inner half of the ring, summed over 10 000
            // particles: the same to the accelerations' tolerance.
            let ratio = t.torque_ours.unwrap() / t.torque_theirs.unwrap();
            assert!((ratio - 1.0).abs() < t.tolerance, "{t:?}");
        } else if t.term == "AV" {
            // The paper's Π_ij carries less angular momentum out than Phantom's halves on
            // the same particles: those carry 1/Ω_i (about 1.18 here) and no pair means.
            let (ours, theirs) = (t.torque_ours.unwrap(), t.torque_theirs.unwrap());
            assert!(ours.abs() < 0.85 * theirs.abs(), "{t:?}");
        }
    }
    for f in [
        "cross_code_ring.md",
        "cross_code_ring.csv",
        "profiles.csv",
        "comparison.csv",
        "terms.csv",
        "sigma.png",
        "sigma.svg",
        "run.toml",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Our numbers at the CI scale, pinned to 4 significant digits.
    let mut snap = String::new();
    for r in &results {
        snap.push_str(&format!(
            "{}: mean R {:.4e}, s² {:.4e}, Σ_max {:.4e}, δA± {:.3} {:.3}\n",
            r.label,
            r.ours.mean_radius,
            r.ours.radial_variance,
            r.ours.sigma_max,
            r.ours.prograde_percent,
            r.ours.retrograde_percent
        ));
    }
    for t in &terms {
        snap.push_str(&format!(
            "{} / {}: median {:.2e}, 99 % {:.2e}, largest {:.2e} at {}\n",
            t.case, t.term, t.median, t.p99, t.worst, t.worst_iorig
        ));
    }
    insta::assert_snapshot!("cross_code_ring_ci", snap);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn check_refuses_dumps_that_cannot_serve() {
    let file = root().join("experiments/cross_code_ring.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let fixtures = root().join("fixtures/phantom").canonicalize().unwrap();
    let try_with = |from: &str, to: String| {
        let t = text.replacen(from, &to, 1);
        CrossCodeExperiment::parse(&t, &file)
            .unwrap_err()
            .to_string()
    };
    let err = try_with(
        "phantom_dump = \"fixtures/phantom/ring_t0\"",
        "phantom_dump = \"fixtures/phantom/no_such_dump\"".into(),
    );
    assert!(
        err.contains("initial.phantom_dump") && err.contains("no_such_dump"),
        "{err}"
    );
    // A small dump holds no velocities to start from.
    let err = try_with(
        "phantom_dump = \"fixtures/phantom/ring_t0\"",
        format!(
            "phantom_dump = \"{}\"",
            fixtures.join("ring_small_dump_t0.1orbit").display()
        ),
    );
    assert!(
        err.contains("initial.phantom_dump") && err.contains("small dump"),
        "{err}"
    );
    // The compared dump must be later than the initial one.
    let err = try_with(
        "compare = \"fixtures/phantom/const_av/ring_noav_t1orbit\"",
        "compare = \"fixtures/phantom/ring_t0\"".into(),
    );
    assert!(
        err.contains("case[0].compare") && err.contains("later"),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
    // A step dump must follow the initial state by one short step: an orbit later is not one.
    let err = try_with(
        "step = \"fixtures/phantom/const_av/ring_noav_step\"",
        "step = \"fixtures/phantom/const_av/ring_noav_t1orbit\"".into(),
    );
    assert!(
        err.contains("case[0].step") && err.contains("one short step"),
        "{err}"
    );
    // Phantom's halved run must end when the compared run does.
    let err = try_with(
        "compare_halved = \"fixtures/phantom/const_av/ring_noav_halved_t1orbit\"",
        "compare_halved = \"fixtures/phantom/const_av/ring_noav_step\"".into(),
    );
    assert!(
        err.contains("case[0].compare_halved") && err.contains("time of `compare`"),
        "{err}"
    );
}

#[test]
fn the_step_study_at_ci_scale() {
    // cross_code_ring_steps: the no-AV ring (and the two AV forms in Phantom's terms) with
    // every criterion a quarter, then an eighth,
    // of cross_code_ring's, beside Phantom's runs of the same (at the CI scale ours ends at
    // 1 % of the orbit).
    let (md, results, terms, out) = run_at_ci_scale("cross_code_ring_steps");
    assert!(terms.is_empty(), "no step dump: no term table");
    assert!(!md.contains("## The accelerations"), "{md}");
    let r = &results[0];
    let (ours, halved) = (&r.ours, r.ours_halved.as_ref().unwrap());
    assert_eq!(ours.time, halved.time);
    // Over 1 % of an orbit without AV the two step sizes agree on the ring's variance to
    // 1e-4 of its growth's scale (s² ≈ 0.99 au², Δs² ≈ 1e-3 au² here).
    assert!((ours.radial_variance - halved.radial_variance).abs() < 1e-4);
    // Phantom's quarter and eighth runs both end one orbit at 10 au after the start.
    let theirs_halved = r.theirs_halved.as_ref().unwrap();
    assert_eq!(r.theirs.time, theirs_halved.time);
    assert!(md.contains("C_cour 0.075, C_force 0.0625"), "{md}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_times_study_at_ci_scale() {
    // cross_code_ring_times: four cases ending at four of Phantom's dumps, each with its own
    // number of synchronisation points at the paper's scale; the CI scale's one replaces them.
    let file = root().join("experiments/cross_code_ring_times.toml");
    let exp = repro::cross_code::CrossCodeExperiment::parse(
        &std::fs::read_to_string(&file).unwrap(),
        &file,
    )
    .unwrap();
    let paper: Vec<usize> = exp.cases.iter().map(|c| c.samples(&exp.numerics)).collect();
    assert_eq!(paper, [5, 10, 15, 20]);
    let ci = exp.at_scale(Scale::Ci);
    assert!(ci.cases.iter().all(|c| c.samples(&ci.numerics) == 1));
    let (_, results, _, out) = run_at_ci_scale("cross_code_ring_times");
    // Each ends at 1 % of its own Phantom dump's time: 0.25, 0.5, 0.75 and 1 orbit.
    let orbit = results[3].theirs.time;
    for (r, f) in results.iter().zip([0.25, 0.5, 0.75, 1.0]) {
        assert!((r.theirs.time / orbit - f).abs() < 1e-9, "{}", r.label);
        assert!(
            (r.ours.time / r.theirs.time - 0.01).abs() < 1e-12,
            "{}",
            r.label
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}

//! The 3D viscosity calibration at the CI scale (2000 particles, 0.4 orbit), the slope fit it
//! rests on, the predictions it is set beside, and the checks of its file.

use repro::Scale;
use repro::report::significant;
use repro::ring_calibration::{CalibrationExperiment, Prediction, slope_with_error};
use repro::runner::RunOptions;

mod common;
use common::{root, scratch};

#[test]
fn the_slope_fit_is_exact_on_a_line_and_its_error_grows_with_scatter() {
    let t: Vec<f64> = (0..21).map(|k| k as f64 * 0.5).collect();
    let line: Vec<f64> = t.iter().map(|t| 2.0 - 0.3 * t).collect();
    let (slope, error) = slope_with_error(&t, &line);
    assert!((slope + 0.3).abs() < 1e-14, "{slope}");
    assert!(error < 1e-14, "{error}");
    // ±δ alternating about the line: the residuals have variance δ² n/(n − 2) after the fit
    // (the alternation is nearly orthogonal to t), so the formal error is about
    // δ/sqrt(Σ(t − t̄)²) = 0.01/sqrt(192.5).
    let noisy: Vec<f64> = line
        .iter()
        .enumerate()
        .map(|(k, y)| y + if k % 2 == 0 { 0.01 } else { -0.01 })
        .collect();
    let (slope, error) = slope_with_error(&t, &noisy);
    assert!((slope + 0.3).abs() < 2e-3, "{slope}");
    let expected = 0.01 / 192.5f64.sqrt();
    assert!(
        (error / expected - 1.0).abs() < 0.1,
        "{error} against {expected}"
    );
}

#[test]
fn the_predictions_are_the_papers_coefficients() {
    // Lodato & Price (2010): α_SS = α ⟨h⟩/(10 H), whatever β and h/H.
    assert_eq!(Prediction::LodatoPrice2010.ratio(0.5, 2.0, 0.7), Some(0.1));
    // Meru & Bate (2012): 31/525 from the linear term, (9/70π) β (h/H)² from the quadratic.
    let mb = |alpha, beta, h| Prediction::MeruBate2012.ratio(alpha, beta, h).unwrap();
    assert!((mb(1.0, 0.0, 0.5) - 31.0 / 525.0).abs() < 1e-15);
    let beta_term = mb(1.0, 2.0, 0.5) - mb(1.0, 0.0, 0.5);
    assert!((beta_term - 9.0 / (70.0 * std::f64::consts::PI)).abs() < 1e-15);
    assert_eq!(Prediction::None.ratio(0.0, 0.0, 1.0), None);
}

#[test]
fn the_calibration_at_ci_scale() {
    let file = root().join("experiments/viscosity_calibration_3d.toml");
    let out = scratch("viscosity-calibration");
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        threads: Some(2),
        ..RunOptions::default()
    };
    let (md, runs) = repro::ring_calibration::repro(&file, &root(), &opts).unwrap();
    let exp = CalibrationExperiment::parse(&std::fs::read_to_string(&file).unwrap(), &file)
        .unwrap()
        .at_scale(Scale::Ci);
    // Two rings of 2000 particles at the CI scale, every case on each.
    assert_eq!(runs.len(), 2 * exp.cases.len());
    let (_, h0, period) = exp.reference();
    assert!((h0 - 0.5).abs() < 1e-12, "H₀ = (H/R)₀ R₀");
    for r in &runs {
        // One sample at the start and one per tenth of an orbit, at the sample times.
        assert_eq!(r.samples.len(), 5, "{}", r.case.label);
        for (k, s) in r.samples.iter().enumerate() {
            assert!(
                (s.time - k as f64 * period / 10.0).abs() < 1e-9 * period,
                "{}: sample {k} at {}",
                r.case.label,
                s.time
            );
        }
        // Every run's ring spreads: pressure and noise without AV, AV on top with it.
        assert!(r.viscosity > 0.0, "{}: ν = {}", r.case.label, r.viscosity);
        assert!(
            r.h_over_h > 0.0 && r.h_over_h.is_finite(),
            "{}",
            r.case.label
        );
    }
    // The AV of the Monaghan-Gingold form with β = 2 spreads a ring more than with β = 0.
    let nu = |label: &str| {
        runs.iter()
            .find(|r| r.case.label == label && r.realisation == 0)
            .map(|r| r.viscosity)
            .unwrap()
    };
    assert!(nu("standard form, α = 1, β = 2") > nu("standard form, α = 1, β = 0"));
    // Both forms come in two α: the table of slopes has a row for each.
    assert_eq!(
        md.matches("| 2000 | disc form, α = 1, β = 0; disc form, α = 0.5")
            .count(),
        1,
        "{md}"
    );
    // The second ring is another draw: its ν differs from the first's.
    let first = runs.iter().filter(|r| r.realisation == 0);
    let second = runs.iter().filter(|r| r.realisation == 1);
    for (a, b) in first.zip(second) {
        assert_eq!(a.case.label, b.case.label);
        assert!(a.viscosity != b.viscosity, "{}", a.case.label);
    }
    // ... and the scatter table has a row for each case with a prediction.
    assert_eq!(
        md.matches("| 2000 | 2 | ").count(),
        exp.cases.len() - 1,
        "{md}"
    );
    for f in [
        "viscosity_calibration_3d.md",
        "viscosity_calibration_3d.csv",
        "viscosity_calibration_3d.parquet",
        "series.csv",
        "alpha_slopes.csv",
        "spreading.png",
        "spreading.svg",
        "run.toml",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Our numbers at the CI scale, 4 significant digits.
    let mut snap = String::new();
    for r in &runs {
        snap.push_str(&format!(
            "{} at N = {} ring {}: ν {}, ⟨h⟩/H {}, s²(end) {}\n",
            r.case.label,
            r.particles,
            r.realisation + 1,
            significant(r.viscosity, 4),
            significant(r.h_over_h, 4),
            significant(r.samples.last().unwrap().radial_variance, 4),
        ));
    }
    insta::assert_snapshot!("viscosity_calibration_3d_ci", snap);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn check_refuses_what_the_calibration_cannot_measure() {
    let file = root().join("experiments/viscosity_calibration_3d.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let refused = |from: &str, to: &str, field: &str| {
        assert!(text.contains(from), "{from}");
        let err = CalibrationExperiment::parse(&text.replacen(from, to, 1), &file)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(field) && err.contains("viscosity_calibration_3d.toml"),
            "{field}: {err}"
        );
        assert!(!err.contains('\n'), "{err}");
    };
    refused(
        "aspect_ratio = 0.05",
        "aspect_ratio = 0.0",
        "gas.aspect_ratio",
    );
    refused(
        "accretion_radius = 1.0",
        "accretion_radius = 4.5",
        "numerics.accretion_radius",
    );
    refused(
        "fit_from_orbits = 1.0",
        "fit_from_orbits = 2.95",
        "run.fit_from_orbits",
    );
    refused(
        "resolutions = [20000, 60000, 160000]",
        "resolutions = []",
        "run.resolutions",
    );
    // One reference, at α = 0 and β = 0, and a case with a prediction needs α > 0.
    refused(
        "prediction = \"none\"",
        "prediction = \"lodato_price_2010\"",
        "case",
    );
    refused(
        "alpha = 0.0\nbeta = 0.0\nprediction = \"none\"",
        "alpha = 0.1\nbeta = 0.0\nprediction = \"none\"",
        "case[0].alpha",
    );
    refused(
        "alpha = 0.5\nbeta = 0.0\nprediction = \"lodato_price_2010\"",
        "alpha = 0.0\nbeta = 0.0\nprediction = \"lodato_price_2010\"",
        "case[2].alpha",
    );
}

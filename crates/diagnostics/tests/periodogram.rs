//! The period finder on synthetic series with a known period.
use diagnostics::periodogram::{dominant_period, lomb_scargle};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Approximately normal (sum of 12 uniforms − 6).
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// Uneven times (gaps up to 3× the mean step, as block steps give) over 20 periods.
fn uneven_times(rng: &mut Rng, span: f64, n: usize) -> Vec<f64> {
    let mut t = vec![0.0];
    let mean = span / n as f64;
    while *t.last().unwrap() < span {
        let dt = mean * (0.2 + 2.8 * rng.uniform()) / 1.6;
        t.push(t.last().unwrap() + dt);
    }
    t
}

/// A sinusoid of period 0.37 plus Gaussian noise of the same amplitude, unevenly sampled:
/// the peak is found to within a tenth of the grid's resolution 1/T, i.e. the period to
/// ≈ P/(10 · periods in the span) = 0.5 % here; we allow 1 %.
#[test]
fn a_noisy_sinusoid_gives_its_period() {
    let mut rng = Rng(42);
    let period = 0.37;
    let t = uneven_times(&mut rng, 20.0 * period, 800);
    let y: Vec<f64> = t
        .iter()
        .map(|&x| (2.0 * std::f64::consts::PI * x / period + 0.3).sin() + rng.normal())
        .collect();
    let (p, power) = dominant_period(&t, &y, 0.1 / period, 10.0 / period, 10.0).unwrap();
    eprintln!("period {p:.5} (true {period}), power {power:.1}");
    assert!((p - period).abs() < 0.01 * period, "found {p}");
}

/// Two tones: the stronger one wins, wherever it lies in the band.
#[test]
fn the_strongest_of_two_tones_wins() {
    let mut rng = Rng(7);
    let t = uneven_times(&mut rng, 30.0, 1500);
    for (strong, weak) in [(1.0_f64, 3.1_f64), (3.1, 1.0)] {
        let y: Vec<f64> = t
            .iter()
            .map(|&x| {
                let w = 2.0 * std::f64::consts::PI * x;
                (w / strong).sin() + 0.5 * (w / weak).cos()
            })
            .collect();
        let (p, _) = dominant_period(&t, &y, 0.1, 5.0, 10.0).unwrap();
        assert!(
            (p - strong).abs() < 0.01 * strong,
            "{strong} vs {weak}: found {p}"
        );
    }
}

/// On an even grid with an integer number of cycles the periodogram of a pure sinusoid of
/// amplitude A has power N A²/(4σ²) = N/2 at its frequency (σ² = A²/2), and ~0 at the
/// other Fourier frequencies.
#[test]
fn even_sampling_gives_the_classical_periodogram() {
    let n = 200;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&x| (2.0 * std::f64::consts::PI * 8.0 * x).cos())
        .collect();
    let p = lomb_scargle(&t, &y, &[8.0, 5.0, 13.0]);
    // σ² uses n − 1: the power is (n − 1)/2.
    assert!((p[0] - (n as f64 - 1.0) / 2.0).abs() < 1e-6, "{}", p[0]);
    assert!(p[1].abs() < 1e-9 && p[2].abs() < 1e-9);
}

#[test]
fn a_flat_or_short_series_has_no_period() {
    assert_eq!(
        dominant_period(&[0.0, 1.0, 2.0], &[1.0, 1.0, 1.0], 0.1, 1.0, 5.0),
        None
    );
    assert_eq!(
        dominant_period(&[0.0, 1.0], &[0.0, 1.0], 0.1, 1.0, 5.0),
        None
    );
}

//! The dominant period of an unevenly sampled series: the Lomb-Scargle periodogram
//! (Lomb 1976; Scargle 1982, Eq. 10),
//!
//!   P(ω) = 1/(2σ²) { [Σ_k y_k cos ω(t_k − τ)]² / Σ_k cos² ω(t_k − τ)
//!                  + [Σ_k y_k sin ω(t_k − τ)]² / Σ_k sin² ω(t_k − τ) },
//!   tan 2ωτ = Σ_k sin 2ωt_k / Σ_k cos 2ωt_k,
//!
//! with y_k the series minus its mean and σ² its variance. For evenly sampled data it reduces
//! to the classical periodogram; uneven sampling is what block time steps give.

/// Normalised Lomb-Scargle power at each frequency (cycles per unit of t).
pub fn lomb_scargle(t: &[f64], y: &[f64], frequencies: &[f64]) -> Vec<f64> {
    let n = t.len().min(y.len());
    if n < 3 {
        return vec![0.0; frequencies.len()];
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let dev: Vec<f64> = y[..n].iter().map(|v| v - mean).collect();
    let var = dev.iter().map(|d| d * d).sum::<f64>() / (n as f64 - 1.0);
    if var <= 0.0 {
        return vec![0.0; frequencies.len()];
    }
    let t0 = t[0];
    frequencies
        .iter()
        .map(|&f| {
            let w = 2.0 * std::f64::consts::PI * f;
            let (mut s2, mut c2) = (0.0, 0.0);
            for &tk in &t[..n] {
                let (s, c) = (2.0 * w * (tk - t0)).sin_cos();
                s2 += s;
                c2 += c;
            }
            let tau = 0.5 * s2.atan2(c2) / w;
            let (mut yc, mut ys, mut cc, mut ss) = (0.0, 0.0, 0.0, 0.0);
            for (&tk, &d) in t[..n].iter().zip(&dev) {
                let (s, c) = (w * (tk - t0 - tau)).sin_cos();
                yc += d * c;
                ys += d * s;
                cc += c * c;
                ss += s * s;
            }
            let a = if cc > 0.0 { yc * yc / cc } else { 0.0 };
            let b = if ss > 0.0 { ys * ys / ss } else { 0.0 };
            (a + b) / (2.0 * var)
        })
        .collect()
}

/// The highest peak of the periodogram between `f_min` and `f_max`, on a grid of spacing
/// 1/(oversample · T) (T the time span), refined by a parabola through the peak and its
/// neighbours. Returns (period, power), or `None` for a series too short or flat.
pub fn dominant_period(
    t: &[f64],
    y: &[f64],
    f_min: f64,
    f_max: f64,
    oversample: f64,
) -> Option<(f64, f64)> {
    let span = t.last()? - t.first()?;
    if span <= 0.0 || f_max <= f_min || f_min <= 0.0 {
        return None;
    }
    let df = 1.0 / (oversample * span);
    let count = ((f_max - f_min) / df).floor() as usize + 1;
    let freqs: Vec<f64> = (0..count).map(|k| f_min + k as f64 * df).collect();
    let power = lomb_scargle(t, y, &freqs);
    let (k, &p) = power.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    if p <= 0.0 {
        return None;
    }
    let mut f = freqs[k];
    if k > 0 && k + 1 < power.len() {
        let (a, b, c) = (power[k - 1], p, power[k + 1]);
        let denom = a - 2.0 * b + c;
        if denom < 0.0 {
            f += 0.5 * df * (a - c) / denom;
        }
    }
    Some((1.0 / f, p))
}

//! Summary statistics of a per-particle quantity, such as a switch value.

/// Mean, median and the fractions above two thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mean: f64,
    pub median: f64,
    pub fraction_above_low: f64,
    pub fraction_above_high: f64,
}

/// Summarises `values` with thresholds `low` and `high`. Empty input gives NaN-free zeros.
pub fn summarise(values: &[f64], low: f64, high: f64) -> Summary {
    if values.is_empty() {
        return Summary {
            mean: 0.0,
            median: 0.0,
            fraction_above_low: 0.0,
            fraction_above_high: 0.0,
        };
    }
    let n = values.len() as f64;
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mid = sorted.len() / 2;
    let median = if sorted.len().is_multiple_of(2) {
        0.5 * (sorted[mid - 1] + sorted[mid])
    } else {
        sorted[mid]
    };
    Summary {
        mean: values.iter().sum::<f64>() / n,
        median,
        fraction_above_low: values.iter().filter(|&&v| v > low).count() as f64 / n,
        fraction_above_high: values.iter().filter(|&&v| v > high).count() as f64 / n,
    }
}

/// The spread of one measured number over independent realisations (seeds) of a run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ensemble {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator); NaN for n < 2.
    pub standard_deviation: f64,
    /// Standard error of the mean, s/√n; NaN for n < 2.
    pub standard_error: f64,
    pub min: f64,
    pub max: f64,
}

impl Ensemble {
    /// The summary of `values` (NaN entries are left out; an empty set gives NaN throughout).
    pub fn of(values: &[f64]) -> Self {
        let v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n < 2 {
            f64::NAN
        } else {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        let fold = |init: f64, f: fn(f64, f64) -> f64| {
            if n == 0 {
                f64::NAN
            } else {
                v.iter().copied().fold(init, f)
            }
        };
        Self {
            n,
            mean,
            standard_deviation: sd,
            standard_error: sd / (n as f64).sqrt(),
            min: fold(f64::INFINITY, f64::min),
            max: fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// The paired differences a_k − b_k over the realisations both have (same index, same
    /// initial state), summarised.
    pub fn paired_difference(a: &[f64], b: &[f64]) -> Self {
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        Self::of(&d)
    }

    /// Half-width of the two-sided 95 % confidence interval of the mean, t₀.₉₇₅(n−1) s/√n;
    /// NaN for n < 2.
    pub fn half_width_95(&self) -> f64 {
        if self.n < 2 {
            f64::NAN
        } else {
            student_t_975(self.n - 1) * self.standard_error
        }
    }
}

/// The 97.5 % quantile of Student's t distribution with `df` degrees of freedom (the factor
/// of a two-sided 95 % interval): tabulated for df ≤ 30 (to the three decimals of the usual
/// tables), the normal 1.960 beyond. NaN for df = 0.
pub fn student_t_975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => T[df - 1],
        _ => 1.960,
    }
}

/// Whether a claimed ordering "a > b" holds beyond the scatter of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The mean paired difference a − b is positive and its 95 % interval excludes 0.
    Holds,
    /// Negative, and its 95 % interval excludes 0.
    Reversed,
    /// The 95 % interval contains 0.
    WithinScatter,
    /// Every paired difference is exactly zero (identical runs).
    Identical,
    /// One realisation: no scatter to compare with.
    OneRealisation,
}

impl Verdict {
    /// The verdict on "a > b" from the paired differences a − b.
    pub fn of(d: &Ensemble) -> Self {
        if d.n < 2 {
            Verdict::OneRealisation
        } else if d.min == 0.0 && d.max == 0.0 {
            Verdict::Identical
        } else if d.mean - d.half_width_95() > 0.0 {
            Verdict::Holds
        } else if d.mean + d.half_width_95() < 0.0 {
            Verdict::Reversed
        } else {
            Verdict::WithinScatter
        }
    }

    /// A short phrase for tables.
    pub fn phrase(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Reversed => "reversed",
            Verdict::WithinScatter => "within the scatter",
            Verdict::Identical => "identical runs",
            Verdict::OneRealisation => "one realisation, no scatter",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ensemble_of_a_known_sample() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, Σ(x − 5)² = 32, s = sqrt(32/7).
        let e = Ensemble::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(e.n, 8);
        assert_eq!(e.mean, 5.0);
        assert!((e.standard_deviation - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert!((e.standard_error - (32.0f64 / 7.0 / 8.0).sqrt()).abs() < 1e-15);
        assert_eq!((e.min, e.max), (2.0, 9.0));
        assert!((e.half_width_95() - 2.365 * e.standard_error).abs() < 1e-15);
    }

    #[test]
    fn one_value_has_no_scatter_and_nan_is_left_out() {
        let e = Ensemble::of(&[3.0, f64::NAN]);
        assert_eq!((e.n, e.mean, e.min, e.max), (1, 3.0, 3.0, 3.0));
        assert!(e.standard_error.is_nan());
        assert_eq!(Verdict::of(&e), Verdict::OneRealisation);
    }

    #[test]
    fn verdicts_follow_the_95_percent_interval() {
        // Differences 1, 2, 3: mean 2, s = 1, s.e. = 1/√3, t(2) = 4.303: interval 2 ± 2.48
        // contains 0.
        let d = Ensemble::paired_difference(&[1.0, 2.0, 3.0], &[0.0, 0.0, 0.0]);
        assert_eq!(Verdict::of(&d), Verdict::WithinScatter);
        // Differences 2.0, 2.1, 1.9, 2.0: clearly positive, and the reverse clearly negative.
        let a = [2.0, 2.1, 1.9, 2.0];
        let zero = [0.0; 4];
        assert_eq!(
            Verdict::of(&Ensemble::paired_difference(&a, &zero)),
            Verdict::Holds
        );
        assert_eq!(
            Verdict::of(&Ensemble::paired_difference(&zero, &a)),
            Verdict::Reversed
        );
        assert_eq!(
            Verdict::of(&Ensemble::paired_difference(&a, &a)),
            Verdict::Identical
        );
    }

    #[test]
    fn student_t_approaches_the_normal_quantile() {
        assert_eq!(student_t_975(4), 2.776);
        assert!(student_t_975(30) > 1.960 && student_t_975(31) == 1.960);
        assert!(student_t_975(0).is_nan());
    }
}

//! Ensembles: a case run from several independent initial states (`[experiment] seeds`).
//! Every number of a table is then a mean with its standard error and range over the
//! realisations, and each ordering the paper claims between two rows is judged on the
//! paired differences (same realisation index, hence the same initial state, in both rows).

use crate::paper::{Ordering, Row};
use diagnostics::stats::{Ensemble, Verdict};

/// A result that belongs to a realisation of a case of an experiment file.
pub trait Realised {
    /// The label of the file's case (shared by its realisations).
    fn case_label(&self) -> &str;
    /// Which realisation (0-based).
    fn realisation(&self) -> usize;
    /// True if this is the row of the paper's table that `row` names.
    fn is_row(&self, row: &Row) -> bool;
}

/// The results grouped by case, in the order the cases first appear, each group in order of
/// realisation.
pub fn by_case<T: Realised>(results: &[T]) -> Vec<Vec<&T>> {
    let mut groups: Vec<Vec<&T>> = Vec::new();
    for r in results {
        match groups
            .iter_mut()
            .find(|g| g[0].case_label() == r.case_label())
        {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    for g in &mut groups {
        g.sort_by_key(|r| r.realisation());
    }
    groups
}

/// The values of `measure` over a group.
pub fn values<T>(group: &[&T], measure: impl Fn(&T) -> f64) -> Vec<f64> {
    group.iter().map(|r| measure(r)).collect()
}

/// A table cell: the value for one realisation, "mean ± s.e." for several, "—" for none (NaN
/// values are left out; `format` writes one number).
pub fn cell(values: &[f64], format: impl Fn(f64) -> String) -> String {
    let e = Ensemble::of(values);
    if e.n == 0 {
        "—".to_owned()
    } else {
        mean_and_error(&e, format)
    }
}

/// A cell whose precision follows its error: for several realisations the standard error to
/// one significant digit (two when that digit is 1) and the mean to the same decimal place
/// ("17.92 ± 0.02", "104.0 ± 0.3"); one realisation is written by `single`, none as "—".
pub fn cell_to_error(values: &[f64], single: impl Fn(f64) -> String) -> String {
    let e = Ensemble::of(values);
    if e.n == 0 {
        return "—".to_owned();
    }
    match (e.n >= 2)
        .then(|| to_error(e.mean, e.standard_error))
        .flatten()
    {
        Some((mean, error)) => format!("{mean} ± {error}"),
        None => single(e.mean),
    }
}

/// A mean and its error written to the error's precision, [`cell_to_error`]'s rule: the error
/// to one significant digit (two when that digit is 1), the mean to the same decimal place.
/// None when the error is not finite or is at round-off of the mean (equal members whose mean
/// is not exact: 6e-16 on 3.73), which is no error.
pub fn to_error(mean: f64, error: f64) -> Option<(String, String)> {
    if !error.is_finite() || error <= 1e-12 * mean.abs() {
        return None;
    }
    // The leading digit of the error, read a hair above its value so that an error that is
    // 0.2 up to round-off (0.19999999999999996) counts as 0.2, not as 0.1999.
    let read = error * (1.0 + 1e-9);
    let exponent = read.log10().floor() as i32;
    let leading = read / 10f64.powi(exponent);
    let last_digit = if leading < 2.0 {
        exponent - 1
    } else {
        exponent
    };
    let decimals = (-last_digit).max(0) as usize;
    let quantum = 10f64.powi(last_digit);
    let round = |v: f64| (v / quantum).round() * quantum;
    Some((
        format!("{:.*}", decimals, round(mean)),
        format!("{:.*}", decimals, round(error)),
    ))
}

/// [`cell_to_error`] in scientific notation, mean and error in the mean's power of ten:
/// "(5.2122 ± 0.0057)e-5"; one realisation is written by `single`, none as "—".
pub fn cell_to_error_scientific(values: &[f64], single: impl Fn(f64) -> String) -> String {
    let e = Ensemble::of(values);
    if e.n == 0 {
        return "—".to_owned();
    }
    if e.n < 2 || !e.standard_error.is_finite() || e.standard_error <= 0.0 || e.mean == 0.0 {
        return single(e.mean);
    }
    let power = e.mean.abs().log10().floor() as i32;
    let scale = 10f64.powi(power);
    let mantissas: Vec<f64> = values
        .iter()
        .filter(|v| !v.is_nan())
        .map(|v| v / scale)
        .collect();
    format!("({})e{power}", cell_to_error(&mantissas, single))
}

/// "mean ± s.e." of an ensemble, the mean alone below two members (the error is written
/// without a sign, whatever `format` does with one).
fn mean_and_error(e: &Ensemble, format: impl Fn(f64) -> String) -> String {
    if e.n < 2 {
        format(e.mean)
    } else {
        format!(
            "{} ± {}",
            format(e.mean),
            format(e.standard_error).trim_start_matches('+')
        )
    }
}

/// The range cell: "[min, max]" for several realisations, "—" for one.
pub fn range(values: &[f64], format: impl Fn(f64) -> String) -> String {
    let e = Ensemble::of(values);
    if e.n < 2 {
        "—".to_owned()
    } else {
        format!("[{}, {}]", format(e.min), format(e.max))
    }
}

/// The paired differences `higher − lower` of `measure` between two groups, over the
/// realisation indices both have.
pub fn paired<T: Realised>(higher: &[&T], lower: &[&T], measure: &dyn Fn(&T) -> f64) -> Ensemble {
    let keyed = |g: &[&T]| -> Vec<(usize, f64)> {
        g.iter().map(|r| (r.realisation(), measure(r))).collect()
    };
    paired_values(&keyed(higher), &keyed(lower))
}

/// The paired differences `higher − lower` of values keyed by realisation index, over the
/// indices both have (in `higher`'s order).
pub fn paired_values(higher: &[(usize, f64)], lower: &[(usize, f64)]) -> Ensemble {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for &(k, h) in higher {
        if let Some(&(_, l)) = lower.iter().find(|(j, _)| *j == k) {
            a.push(h);
            b.push(l);
        }
    }
    Ensemble::paired_difference(&a, &b)
}

/// A measure judged in the orderings table: its name and how to read it from a result.
pub type Measure<'a, T> = (&'a str, &'a dyn Fn(&T) -> f64);

/// The markdown section that judges each of `orderings` on each measure: the mean paired
/// difference higher − lower ± its standard error, and whether the ordering holds beyond
/// the scatter (95 % interval, Student's t). Orderings whose rows the run lacks are left
/// out; no section when none is left.
pub fn orderings_markdown<T: Realised>(
    results: &[T],
    orderings: &[Ordering],
    measures: &[Measure<T>],
    format: impl Fn(f64) -> String,
) -> String {
    let groups = by_case(results);
    let find = |row: &Row| groups.iter().find(|g| g[0].is_row(row));
    let mut lines = Vec::new();
    for o in orderings {
        let (Some(h), Some(l)) = (find(&o.higher), find(&o.lower)) else {
            continue;
        };
        let mut line = format!(
            "| {} | {} > {} |",
            o.claim,
            row_name(&o.higher),
            row_name(&o.lower)
        );
        for (_, m) in measures {
            let d = paired(h, l, *m);
            let diff = mean_and_error(&d, &format);
            line.push_str(&format!(" {diff} | {} |", Verdict::of(&d).phrase()));
        }
        lines.push(line);
    }
    if lines.is_empty() {
        return String::new();
    }
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    let mut s = format!(
        "\n## The paper's orderings against the scatter ({n} realisation{})\n\n",
        if n == 1 { "" } else { "s" }
    );
    s.push_str("| claim | rows |");
    for (name, _) in measures {
        s.push_str(&format!(" {name}: higher − lower | verdict |"));
    }
    s.push_str("\n|---|---|");
    for _ in measures {
        s.push_str("---|---|");
    }
    s.push('\n');
    for l in lines {
        s.push_str(&l);
        s.push('\n');
    }
    s.push_str(
        "\nDifferences are paired: realisation k of both rows starts from the same initial \
         state. Mean ± standard error over the realisations; \"holds\" when the two-sided 95 % \
         interval (Student's t) lies above zero, \"reversed\" when below, \"within the scatter\" \
         when it contains zero.\n",
    );
    s
}

fn row_name(r: &Row) -> String {
    format!(
        "{} α={:.1}{}",
        r.switch,
        r.alpha,
        if r.pressure { " (p)" } else { "" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    struct R(&'static str, usize, f64);
    impl Realised for R {
        fn case_label(&self) -> &str {
            self.0
        }
        fn realisation(&self) -> usize {
            self.1
        }
        fn is_row(&self, row: &Row) -> bool {
            row.switch == self.0
        }
    }

    #[test]
    fn pairs_by_realisation_and_judges_orderings() {
        // Realisations in mixed order; "B" is above "NK" by 1.0, 1.1, 0.9 when paired by
        // index (unpaired, B's own scatter of ±2 would hide it).
        let results = vec![
            R("B", 1, 3.1),
            R("NK", 0, 0.0),
            R("B", 0, 1.0),
            R("NK", 2, 4.1),
            R("NK", 1, 2.0),
            R("B", 2, 5.0),
        ];
        let groups = by_case(&results);
        assert_eq!(groups.len(), 2);
        assert_eq!(
            groups[0].iter().map(|r| r.1).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
        let d = paired(&groups[0], &groups[1], &|r: &R| r.2);
        assert_eq!(d.n, 3);
        assert!((d.mean - 1.0).abs() < 1e-12);
        assert_eq!(Verdict::of(&d), Verdict::Holds);
        let o = [Ordering {
            claim: "B above NK",
            higher: Row {
                alpha: 1.0,
                switch: "B",
                pressure: false,
            },
            lower: Row {
                alpha: 1.0,
                switch: "NK",
                pressure: false,
            },
        }];
        let md = orderings_markdown(&results, &o, &[("x", &|r: &R| r.2)], |v| format!("{v:.2}"));
        assert!(
            md.contains("| B above NK | B α=1.0 > NK α=1.0 | 1.00 ± 0.06 | holds |"),
            "{md}"
        );
        assert!(md.contains("(3 realisations)"));
    }

    #[test]
    fn cells_show_one_value_or_mean_and_error() {
        let f = |v: f64| format!("{v:.1}");
        assert_eq!(cell(&[2.0], f), "2.0");
        assert_eq!(range(&[2.0], f), "—");
        assert_eq!(cell(&[1.0, 3.0], f), "2.0 ± 1.0");
        assert_eq!(range(&[1.0, 3.0], f), "[1.0, 3.0]");
        assert_eq!(cell(&[f64::NAN], f), "—");
        assert_eq!(cell(&[1.0, 3.0], |v| format!("{v:+.1}")), "+2.0 ± 1.0");
    }

    #[test]
    fn cells_to_error_round_the_mean_where_the_error_ends() {
        let single = |v: f64| format!("{v:.3}");
        // s.e. of [a, b] is |a − b|/2.
        assert_eq!(cell_to_error(&[17.9, 17.94], single), "17.92 ± 0.02");
        assert_eq!(cell_to_error(&[10.0, 10.24], single), "10.12 ± 0.12");
        assert_eq!(cell_to_error(&[103.7, 104.3], single), "104.0 ± 0.3");
        assert_eq!(cell_to_error(&[1000.0, 1600.0], single), "1300 ± 300");
        // s.e. 0.2 up to round-off: one digit, as for 0.2 itself.
        assert_eq!(cell_to_error(&[-2.0, -2.4], single), "-2.2 ± 0.2");
        assert_eq!(cell_to_error(&[2.5], single), "2.500");
        assert_eq!(cell_to_error(&[2.5, 2.5], single), "2.500");
        // Equal members whose mean and error carry round-off (a gap width of whole radial
        // bins) have no error, not 16 decimals of it.
        let w = 56.0 / 15.0;
        let bins = [w, 56.0 / 15.0 * (1.0 + f64::EPSILON), w];
        assert!(Ensemble::of(&bins).standard_error > 0.0);
        assert_eq!(cell_to_error(&bins, single), "3.733");
        assert_eq!(cell_to_error(&[], single), "—");
    }

    #[test]
    fn a_mean_and_its_error_share_the_error_s_last_digit() {
        let pair = |m: &str, e: &str| Some((m.to_owned(), e.to_owned()));
        assert_eq!(to_error(70.6667, 5.0442), pair("71", "5"));
        assert_eq!(to_error(-0.10516, 0.00937), pair("-0.105", "0.009"));
        assert_eq!(to_error(0.0594, 0.0157), pair("0.059", "0.016"));
        assert_eq!(to_error(3.73, 0.0), None);
        assert_eq!(to_error(3.73, 4e-16), None);
        assert_eq!(to_error(1.0, f64::NAN), None);
    }

    #[test]
    fn scientific_cells_to_error_share_the_mean_s_power_of_ten() {
        let single = |v: f64| format!("{v:.3e}");
        // mean 5.21e-5, s.e. |a − b|/2 = 5e-8 = 0.005e-5.
        assert_eq!(
            cell_to_error_scientific(&[5.205e-5, 5.215e-5], single),
            "(5.210 ± 0.005)e-5"
        );
        assert_eq!(
            cell_to_error_scientific(&[-2.0e-3, -2.6e-3], single),
            "(-2.3 ± 0.3)e-3"
        );
        assert_eq!(cell_to_error_scientific(&[7.0e-4], single), "7.000e-4");
        assert_eq!(cell_to_error_scientific(&[f64::NAN], single), "—");
    }
}

//! Every experiment file, mutated thousands of ways, goes through the validation path that
//! `cargo xtask check` and `repro` use: each mutant must come back, quickly, either as a
//! valid experiment or as an error that names the file. No panic, no hang; and a mutant
//! that puts a non-finite number anywhere is always refused.
//!
//! Mutations (a seeded generator, so the set is the same on every run): each line deleted;
//! each line duplicated; each number replaced by 0, -1, inf, nan, 1e12, 10^12 as an integer
//! and 2^64 − 1; each value given the wrong type; the text cut at random bytes; the keys of
//! two lines swapped.

use repro::kinds::check_text;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A validation that takes longer than this is a hang (the slowest honest one reads a few
/// KiB of TOML: well under a millisecond).
const TIME_BOUND: Duration = Duration::from_secs(2);

const REPLACEMENTS: [&str; 7] = [
    "0",
    "-1",
    "inf",
    "nan",
    "1e12",
    "1000000000000",
    "18446744073709551615",
];

fn experiment_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 10,
        "experiments/ should hold every table and figure"
    );
    files
}

/// splitmix64: the mutants' positions are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The byte ranges of the numbers in a line's value (after `=`, outside strings and
/// comments).
fn numbers(line: &str) -> Vec<(usize, usize)> {
    if line.trim_start().starts_with('#') {
        return Vec::new();
    }
    let Some(eq) = line.find('=') else {
        return Vec::new();
    };
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut in_string = false;
    let mut i = eq + 1;
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_string = !in_string;
        } else if !in_string && c == b'#' {
            break;
        } else if !in_string
            && (c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && !b[i - 1].is_ascii_alphanumeric()
        {
            let start = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b"._eE".contains(&b[i])
                    || (b"+-".contains(&b[i]) && b"eE".contains(&b[i - 1])))
            {
                i += 1;
            }
            out.push((start, i));
            continue;
        }
        i += 1;
    }
    out
}

/// One mutant: its text, what was done, and whether it puts a non-finite number into the
/// file (those must be refused).
struct Mutant {
    text: String,
    what: String,
    non_finite: bool,
}

fn mutants(text: &str, rng: &mut Rng) -> Vec<Mutant> {
    let lines: Vec<&str> = text.lines().collect();
    let join = |ls: &[String]| ls.join("\n") + "\n";
    let owned: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let mut out = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        let mut v = owned.clone();
        v.remove(k);
        out.push(Mutant {
            text: join(&v),
            what: format!("line {} deleted", k + 1),
            non_finite: false,
        });
        let mut v = owned.clone();
        v.insert(k, line.to_string());
        out.push(Mutant {
            text: join(&v),
            what: format!("line {} duplicated", k + 1),
            non_finite: false,
        });
        for (start, end) in numbers(line) {
            for r in REPLACEMENTS {
                let mut v = owned.clone();
                v[k] = format!("{}{r}{}", &line[..start], &line[end..]);
                out.push(Mutant {
                    text: join(&v),
                    what: format!("line {}: {} -> {r}", k + 1, &line[start..end]),
                    non_finite: r == "inf" || r == "nan",
                });
            }
            let mut v = owned.clone();
            v[k] = format!("{}\"text\"{}", &line[..start], &line[end..]);
            out.push(Mutant {
                text: join(&v),
                what: format!("line {}: number -> string", k + 1),
                non_finite: false,
            });
        }
        for (from, to) in [("true", "1"), ("false", "\"no\""), ("\"", "1 #")] {
            if let Some(eq) = line.find('=')
                && let Some(at) = line[eq..].find(from)
            {
                let at = eq + at;
                let mut v = owned.clone();
                v[k] = format!("{}{to}{}", &line[..at], &line[at + from.len()..]);
                out.push(Mutant {
                    text: join(&v),
                    what: format!("line {}: {from} -> {to}", k + 1),
                    non_finite: false,
                });
            }
        }
    }
    for _ in 0..40 {
        let mut cut = rng.below(text.len());
        while !text.is_char_boundary(cut) {
            cut -= 1;
        }
        out.push(Mutant {
            text: text[..cut].to_string(),
            what: format!("cut at byte {cut}"),
            non_finite: false,
        });
    }
    let keyed: Vec<usize> = (0..lines.len())
        .filter(|&k| {
            let l = lines[k].trim_start();
            !l.starts_with('#') && !l.starts_with('[') && l.contains('=')
        })
        .collect();
    for _ in 0..40 {
        let (a, b) = (keyed[rng.below(keyed.len())], keyed[rng.below(keyed.len())]);
        let key = |l: &str| l[..l.find('=').unwrap()].to_string();
        let rest = |l: &str| l[l.find('=').unwrap()..].to_string();
        let mut v = owned.clone();
        v[a] = key(lines[b]) + &rest(lines[a]);
        v[b] = key(lines[a]) + &rest(lines[b]);
        out.push(Mutant {
            text: join(&v),
            what: format!("keys of lines {} and {} swapped", a + 1, b + 1),
            non_finite: false,
        });
    }
    out
}

#[test]
fn every_mutant_of_every_experiment_file_is_refused_by_name_or_valid() {
    // The panic hook would print thousands of reports if validation panicked: count them
    // instead.
    let start = Instant::now();
    let mut rng = Rng(20100415);
    let (mut total, mut refused) = (0, 0);
    let mut failures = Vec::new();
    for file in experiment_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            check_text(&text, &file).is_ok(),
            "{} itself is valid",
            file.display()
        );
        let name = file.display().to_string();
        for m in mutants(&text, &mut rng) {
            total += 1;
            let t0 = Instant::now();
            let outcome = std::panic::catch_unwind(|| check_text(&m.text, &file));
            let took = t0.elapsed();
            let problem = match outcome {
                Err(_) => Some("panicked".to_string()),
                Ok(_) if took > TIME_BOUND => Some(format!("took {took:?}")),
                Ok(Ok(_)) if m.non_finite => Some("accepted a non-finite number".to_string()),
                Ok(Ok(_)) => None,
                Ok(Err(e)) => {
                    refused += 1;
                    let msg = e.to_string();
                    (!msg.starts_with(&name)).then(|| format!("error without the file: {msg}"))
                }
            };
            if let Some(p) = problem {
                failures.push(format!("{} ({}): {p}", file.display(), m.what));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {total} mutants failed:\n{}",
        failures.len(),
        failures[..failures.len().min(40)].join("\n")
    );
    assert!(total > 5000, "only {total} mutants");
    // Most mutations break a file: a validation that accepted nearly everything would be
    // checking nothing.
    assert!(
        refused * 2 > total,
        "only {refused} of {total} mutants refused"
    );
    eprintln!(
        "{total} mutants, {refused} refused, in {:.2} s",
        start.elapsed().as_secs_f64()
    );
}

#[test]
fn the_number_finder_sees_every_number_of_a_line() {
    let line = r#"x = [-1.5e-3, 20_000, 7] # 3 in a comment, "4" in a string"#;
    let found: Vec<&str> = numbers(line).iter().map(|&(a, b)| &line[a..b]).collect();
    assert_eq!(found, ["-1.5e-3", "20_000", "7"]);
    assert!(numbers("# a comment, x = 1").is_empty());
    let line = r#"switch = { kind = "tdv", alpha_min = 0.1 }"#;
    let found: Vec<&str> = numbers(line).iter().map(|&(a, b)| &line[a..b]).collect();
    assert_eq!(found, ["0.1"]);
}

//! The paper's published numbers, in one place, each tagged with its table and row.
//! They are only ever printed beside ours; no code path compares against them to decide
//! anything.

/// One published value.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    pub table: &'static str,
    /// The row as the paper labels it.
    pub row: &'static str,
    pub alpha: f64,
    pub switch: &'static str,
    pub value: f64,
}

/// Table 2 of Cartwright & Stamatellos (2010): δΣ(%) in the ring-spreading test.
pub const TABLE2: &[Reference] = &[
    Reference {
        table: "Table 2",
        row: "0.0 None",
        alpha: 0.0,
        switch: "None",
        value: 0.00,
    },
    Reference {
        table: "Table 2",
        row: "0.1 None",
        alpha: 0.1,
        switch: "None",
        value: 1.08,
    },
    Reference {
        table: "Table 2",
        row: "0.5 None",
        alpha: 0.5,
        switch: "None",
        value: 2.18,
    },
    Reference {
        table: "Table 2",
        row: "1.0 None",
        alpha: 1.0,
        switch: "None",
        value: 3.39,
    },
    Reference {
        table: "Table 2",
        row: "1.0 B",
        alpha: 1.0,
        switch: "B",
        value: 0.72,
    },
    Reference {
        table: "Table 2",
        row: "1.0 TDV",
        alpha: 1.0,
        switch: "TDV",
        value: 0.92,
    },
    Reference {
        table: "Table 2",
        row: "1.0 NK",
        alpha: 1.0,
        switch: "NK",
        value: 0.00,
    },
];

/// The paper's δΣ for a case, if the paper has that row.
pub fn table2_delta_sigma(alpha: f64, switch: &str) -> Option<f64> {
    TABLE2
        .iter()
        .find(|r| (r.alpha - alpha).abs() < 1e-9 && r.switch == switch)
        .map(|r| r.value)
}

/// Table 1 of Cartwright & Stamatellos (2010): mean B and NK over 80 000 particles.
/// (disc, region, quantity, value); region "disk" is the disc outside the convergence zone.
pub const TABLE1: &[(&str, &str, &str, f64)] = &[
    ("random", "disk", "B", 0.11),
    ("random", "disk", "NK", 0.003),
    ("settled", "disk", "B", 0.052),
    ("settled", "conv", "B", 0.116),
    ("settled", "disk", "NK", 0.060),
    ("settled", "conv", "NK", 0.774),
];

/// The paper's Table 1 value, if it has one.
pub fn table1_value(disc: &str, region: &str, quantity: &str) -> Option<f64> {
    TABLE1
        .iter()
        .find(|r| r.0 == disc && r.1 == region && r.2 == quantity)
        .map(|r| r.3)
}

/// Table 3 of Cartwright & Stamatellos (2010): percentages of particles in prograde (δA+) and
/// retrograde (δA−) alignments after 200 yr. (α, pressure, switch, δA+, δA−).
pub const TABLE3: &[(f64, bool, &str, f64, f64)] = &[
    (0.0, false, "None", 18.0, 18.0),
    (0.1, false, "None", 26.0, 14.0),
    (0.5, false, "None", 28.0, 12.0),
    (1.0, false, "None", 28.0, 11.0),
    (1.0, false, "B", 27.0, 14.0),
    (1.0, false, "TDV", 28.0, 13.0),
    (1.0, false, "NK", 19.0, 18.0),
    (0.0, true, "None", 20.0, 20.0),
    (0.1, true, "None", 24.0, 15.0),
    (0.5, true, "None", 22.0, 15.0),
    (1.0, true, "None", 35.0, 11.0),
    (1.0, true, "B", 30.0, 12.0),
    (1.0, true, "TDV", 32.0, 12.0),
    (1.0, true, "NK", 23.0, 17.0),
];

/// The paper's initial random disc: 18 % prograde and 18 % retrograde (Sect. 6.2).
pub const TABLE3_INITIAL: (f64, f64) = (18.0, 18.0);

/// The paper's (δA+, δA−) for a Table 3 row, if it has that row.
pub fn table3_alignments(alpha: f64, pressure: bool, switch: &str) -> Option<(f64, f64)> {
    TABLE3
        .iter()
        .find(|r| (r.0 - alpha).abs() < 1e-9 && r.1 == pressure && r.2 == switch)
        .map(|r| (r.3, r.4))
}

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

/// A row of Table 2 or 3 as an ordering names it.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub alpha: f64,
    pub switch: &'static str,
    /// Table 3's pressure column (Table 2 has none: false).
    pub pressure: bool,
}

/// An ordering the paper states between two rows of a table: `higher` has the larger value
/// of the table's measure (δΣ in Table 2, the excess δA+ − δA− in Table 3).
#[derive(Debug, Clone, Copy)]
pub struct Ordering {
    /// Where the paper says it, and what it says.
    pub claim: &'static str,
    pub higher: Row,
    pub lower: Row,
}

const fn row(alpha: f64, switch: &'static str, pressure: bool) -> Row {
    Row {
        alpha,
        switch,
        pressure,
    }
}

/// The orderings of Table 2 (Sect. 6.1: "the ring spread more quickly ... with increasing
/// values of α"; "implementing B and keeping α = 1.0 ... giving a smaller δΣ than that
/// obtained when α was reduced to 0.1"; "TDV worked slightly less well, δΣ being larger than
/// for B"; Sect. 7: with NK "the ring did not spread at all").
pub const TABLE2_ORDERINGS: &[Ordering] = &[
    Ordering {
        claim: "δΣ rises with α (Sect. 6.1)",
        higher: row(0.1, "None", false),
        lower: row(0.0, "None", false),
    },
    Ordering {
        claim: "δΣ rises with α (Sect. 6.1)",
        higher: row(0.5, "None", false),
        lower: row(0.1, "None", false),
    },
    Ordering {
        claim: "δΣ rises with α (Sect. 6.1)",
        higher: row(1.0, "None", false),
        lower: row(0.5, "None", false),
    },
    Ordering {
        claim: "B lowers δΣ at α = 1 (Table 2)",
        higher: row(1.0, "None", false),
        lower: row(1.0, "B", false),
    },
    Ordering {
        claim: "TDV lowers δΣ at α = 1 (Table 2)",
        higher: row(1.0, "None", false),
        lower: row(1.0, "TDV", false),
    },
    Ordering {
        claim: "B at α = 1 below no switch at α = 0.1 (Sect. 6.1)",
        higher: row(0.1, "None", false),
        lower: row(1.0, "B", false),
    },
    Ordering {
        claim: "TDV above B (Sect. 6.1)",
        higher: row(1.0, "TDV", false),
        lower: row(1.0, "B", false),
    },
    Ordering {
        claim: "NK lowest: below B (Sect. 7)",
        higher: row(1.0, "B", false),
        lower: row(1.0, "NK", false),
    },
    Ordering {
        claim: "NK lowest: below TDV (Sect. 7)",
        higher: row(1.0, "TDV", false),
        lower: row(1.0, "NK", false),
    },
];

/// The orderings of Table 3 in the excess δA+ − δA−, without and with pressure (Sect. 6.2:
/// AV "even at quite a low level" builds an excess; Sects. 7-8 and the numbers of Table 3:
/// none > TDV > B > NK at α = 1).
pub const TABLE3_ORDERINGS: &[Ordering] = &[
    Ordering {
        claim: "AV builds an excess (Sect. 6.2)",
        higher: row(0.1, "None", false),
        lower: row(0.0, "None", false),
    },
    Ordering {
        claim: "TDV lowers the excess (Table 3)",
        higher: row(1.0, "None", false),
        lower: row(1.0, "TDV", false),
    },
    Ordering {
        claim: "B below TDV (Table 3)",
        higher: row(1.0, "TDV", false),
        lower: row(1.0, "B", false),
    },
    Ordering {
        claim: "NK below B (Sect. 7)",
        higher: row(1.0, "B", false),
        lower: row(1.0, "NK", false),
    },
    Ordering {
        claim: "AV builds an excess, with pressure (Sect. 6.2)",
        higher: row(0.1, "None", true),
        lower: row(0.0, "None", true),
    },
    Ordering {
        claim: "TDV lowers the excess, with pressure (Table 3)",
        higher: row(1.0, "None", true),
        lower: row(1.0, "TDV", true),
    },
    Ordering {
        claim: "B below TDV, with pressure (Table 3)",
        higher: row(1.0, "TDV", true),
        lower: row(1.0, "B", true),
    },
    Ordering {
        claim: "NK below B, with pressure (Sect. 7)",
        higher: row(1.0, "B", true),
        lower: row(1.0, "NK", true),
    },
];

/// The ordering of Figure 5 (Sect. 7: "the spirals and shocks are slightly better defined
/// when using the NK method"), judged on the wake contrast.
pub const FIG5_ORDERINGS: &[Ordering] = &[Ordering {
    claim: "NK's spirals better defined than B's (Sect. 7)",
    higher: row(1.0, "NK", false),
    lower: row(1.0, "B", false),
}];

//! The table of a scenario's fields: each input described once (key, label,
//! unit, widget attribute, CLI flag, section, choices) for every front end —
//! the page, the widget, the URL and the command line.

/// One input of a scenario, described once for every front end: its key (JSON,
/// URL fragment, error fields), the page's label (also the input's accessible
/// name), its unit, the widget attribute and the command-line flag.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    pub key: &'static str,
    pub label: &'static str,
    pub unit: &'static str,
    pub attr: &'static str,
    pub flag: &'static str,
    /// A number (the page shows a number input), not an expression.
    pub numeric: bool,
    /// Where the page shows it.
    pub section: Section,
    /// For a choice, its values and their labels (the page shows a menu).
    pub choices: &'static [(&'static str, &'static str)],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    Main,
    /// "Real plant differing from the model".
    Mismatch,
    /// "Beyond the ideal loop" (issue 11): off by default.
    Beyond,
}

const FAULT_MODES: &[(&str, &str)] = &[
    ("output-loss", "output loss (plant 1's output lost)"),
    ("actuator-loss", "actuator loss (u1 lost)"),
    ("stuck", "stuck (plant 1's output frozen)"),
    ("bias", "bias (output offset by the value)"),
    ("drift", "drift (offset growing at the value per s)"),
];
const COMPENSATE: &[(&str, &str)] = &[
    ("always", "always (the paper's Figure 1)"),
    ("on-detection", "on detection"),
];
const ESTIMATOR_INPUTS: &[(&str, &str)] = &[
    ("applied", "applied u2 (as measured)"),
    ("commanded", "commanded u2"),
];

const fn field(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    attr: &'static str,
    flag: &'static str,
    numeric: bool,
) -> Field {
    Field {
        key,
        label,
        unit,
        attr,
        flag,
        numeric,
        section: Section::Main,
        choices: &[],
    }
}

const fn in_section(f: Field, section: Section) -> Field {
    Field { section, ..f }
}

const fn with_choices(f: Field, choices: &'static [(&'static str, &'static str)]) -> Field {
    Field { choices, ..f }
}

/// Every field, in the order the page shows them.
pub const FIELD_COUNT: usize = 25;
pub const FIELD_TABLE: [Field; FIELD_COUNT] = [
    field("g1", "G1(s)", "", "g1", "--g1", false),
    field("g2", "G2(s)", "", "g2", "--g2", false),
    field("q", "q(s)", "", "q", "--q", false),
    field("Q", "Q(s)", "", "estimator-q", "--Q", false),
    field("r1", "r1(t)", "", "r1", "--r1", false),
    field("r2", "r2(t)", "", "r2", "--r2", false),
    field(
        "fault_time",
        "Fault time",
        "s",
        "fault-time",
        "--fault-time",
        true,
    ),
    with_choices(
        field(
            "fault_mode",
            "Fault mode",
            "",
            "mode",
            "--fault-mode",
            false,
        ),
        FAULT_MODES,
    ),
    field(
        "severity",
        "Severity",
        "1 = total loss",
        "severity",
        "--severity",
        true,
    ),
    in_section(
        field(
            "plant_g1",
            "Real G1(s)",
            "",
            "plant-g1",
            "--plant-g1",
            false,
        ),
        Section::Mismatch,
    ),
    in_section(
        field(
            "plant_g2",
            "Real G2(s)",
            "",
            "plant-g2",
            "--plant-g2",
            false,
        ),
        Section::Mismatch,
    ),
    field(
        "params",
        "Parameters",
        "e.g. k=1.2, tau=0.01 in 0.001..0.1 (a slider each); use them by name",
        "params",
        "--params",
        false,
    ),
    field("t_end", "Horizon", "s", "t-end", "--t-end", true),
    field("dt", "Sample step", "s", "dt", "--dt", true),
    in_section(
        field(
            "fault_value",
            "Fault value",
            "bias; per s for drift",
            "fault-value",
            "--fault-value",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "repair_time",
            "Repair time",
            "s; empty: never",
            "repair-time",
            "--repair-time",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "fault_when",
            "Fault when",
            "e.g. y > 0.9, or t > 5 and abs(y) > 0.9; replaces the fault time",
            "fault-when",
            "--fault-when",
            false,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "u2_limit",
            "u2 limit",
            "|u2| ≤ U; empty: none",
            "u2-limit",
            "--u2-limit",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        with_choices(
            field(
                "estimator_input",
                "Estimator reads",
                "",
                "estimator-input",
                "--estimator-input",
                false,
            ),
            ESTIMATOR_INPUTS,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "detect_threshold",
            "Detect |d̂| >",
            "threshold H; empty: no detector",
            "detect-threshold",
            "--detect-threshold",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "detect_dwell",
            "Detect dwell",
            "s that |d̂| > H must hold",
            "detect-dwell",
            "--detect-dwell",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        with_choices(
            field(
                "compensate",
                "Compensate",
                "",
                "compensate",
                "--compensate",
                false,
            ),
            COMPENSATE,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "noise_rms",
            "Noise RMS",
            "on the measured y; 0: none",
            "noise-rms",
            "--noise-rms",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "noise_seed",
            "Noise seed",
            "",
            "noise-seed",
            "--noise-seed",
            true,
        ),
        Section::Beyond,
    ),
    in_section(
        field(
            "noise_dt",
            "Noise step",
            "s each value holds; empty: dt",
            "noise-dt",
            "--noise-dt",
            true,
        ),
        Section::Beyond,
    ),
];

/// The keys of [`FIELD_TABLE`], in its order.
pub const FIELDS: [&str; FIELD_COUNT] = {
    let mut keys = [""; FIELD_COUNT];
    let mut i = 0;
    while i < FIELD_COUNT {
        keys[i] = FIELD_TABLE[i].key;
        i += 1;
    }
    keys
};

/// A field by its key, its widget attribute or its flag (without the dashes).
pub fn find_field(name: &str) -> Option<&'static Field> {
    FIELD_TABLE
        .iter()
        .find(|f| f.key == name || f.attr == name || f.flag.trim_start_matches('-') == name)
}

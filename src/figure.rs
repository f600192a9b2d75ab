//! The playground's plots by name, and the share of a time plot's axis a
//! view shows: what the page's thread keeps of a plot (which, and its zoom)
//! without the drawing code (`plot`), which only the worker runs.

use crate::scenario::Scenario;

/// The plots of the playground; the first three are the paper's Figures 2–4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Figure {
    /// Figure 2: plant normal throughout, d̂ against G1u1.
    EstimatorNormal,
    /// Figure 3: plant broken throughout, d̂ against G1u1.
    EstimatorBroken,
    /// Figure 4: fault at t_f, y against G2u2.
    Output,
    /// y_nominal, y with and without compensation.
    Recovery,
    /// The control effort u2, on its own scale.
    Effort,
    /// The frequency view: Bode magnitude and phase (src/freq.rs).
    Bode,
}

pub const ALL: [Figure; 6] = [
    Figure::EstimatorNormal,
    Figure::EstimatorBroken,
    Figure::Output,
    Figure::Recovery,
    Figure::Effort,
    Figure::Bode,
];

impl Figure {
    /// Whether the figure can change when `field` changes in `sc` (a field it
    /// does not depend on leaves its picture as it is).
    ///
    /// Figures 2 and 3 have no fault time. Their estimate d̂ = (1+Q)(G1u1 +
    /// G2u2 − y) (eq. 10) sees u2 only through (G2 − G2_plant)u2, since y holds
    /// G2_plant u2: with the plant's G2 the model's, and the estimator fed the
    /// u2 that plant 2 receives, what shapes u2 alone (q, r2, the limit, the
    /// detector that decides when to compensate) cannot move them. The frequency view is of the model's
    /// blocks and r1's frequency.
    pub fn depends_on(self, field: &str, sc: &Scenario) -> bool {
        match self {
            // The parameters too: a block or r1 may name one.
            Figure::Bode => matches!(field, "g1" | "g2" | "q" | "Q" | "r1" | "params"),
            Figure::EstimatorNormal | Figure::EstimatorBroken => {
                let g2_exact = sc.plant_g2.trim().is_empty() || sc.plant_g2 == sc.g2;
                let sees_applied = sc.u2_limit.is_none()
                    || sc.estimator_input == crate::scenario::EstimatorInput::Applied;
                let shapes_u2_only = matches!(
                    field,
                    "q" | "r2" | "u2_limit" | "compensate" | "detect_threshold" | "detect_dwell"
                );
                field != "fault_time" && !(g2_exact && sees_applied && shapes_u2_only)
            }
            _ => true,
        }
    }

    /// Short names for attributes and file names: fig2, fig3, fig4, recovery, effort.
    pub fn key(self) -> &'static str {
        match self {
            Figure::EstimatorNormal => "fig2",
            Figure::EstimatorBroken => "fig3",
            Figure::Output => "fig4",
            Figure::Recovery => "recovery",
            Figure::Effort => "effort",
            Figure::Bode => "bode",
        }
    }
    pub fn from_key(k: &str) -> Option<Figure> {
        ALL.iter().copied().find(|f| f.key() == k.trim())
    }
    /// `ftc plot --figure N`: 2, 3, 4 as in the paper, 5 recovery, 6 effort.
    pub fn from_number(n: u32) -> Option<Figure> {
        ALL.get((n as usize).checked_sub(2)?).copied()
    }
    pub fn title(self) -> &'static str {
        match self {
            Figure::EstimatorNormal => "Fig. 2: plant normal, d̂ and G1u1",
            Figure::EstimatorBroken => "Fig. 3: plant broken throughout, d̂ and G1u1",
            Figure::Output => "Fig. 4: fault at t_f, y and G2u2",
            Figure::Recovery => "Recovery: y with and without compensation",
            Figure::Effort => "Control effort u2",
            Figure::Bode => "Frequency view: magnitude (dB) and phase over ω",
        }
    }
}

/// The share of a time plot's axis shown, (from, to) in [0, 1]: (0, 1) is the
/// whole run. A zoom is kept as a share, so it follows an edit of the horizon.
pub type View = (f64, f64);

/// The whole axis.
pub const WHOLE: View = (0.0, 1.0);

/// The narrowest view, as a share of the axis (2 ms of 20 s).
pub const NARROWEST: f64 = 1e-4;

/// `view` made valid: at least [`NARROWEST`] wide, at most the whole axis, inside it.
pub fn clamp_view((a, b): View) -> View {
    let w = crate::sort::clamp(b - a, NARROWEST, 1.0);
    let w = if w.is_finite() { w } else { 1.0 };
    let a = if a.is_finite() { crate::sort::clamp(a, 0.0, 1.0 - w) } else { 0.0 };
    (a, a + w)
}

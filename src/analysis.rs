//! The JSON facts about one transfer function that `ftc analyze` prints and
//! the page's design panel shows.

use crate::poly::roots_json;
use crate::tf::Tf;
use serde::Serialize;

#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Analysis {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    pub poles: Vec<[f64; 2]>,
    pub zeros: Vec<[f64; 2]>,
    pub gain: f64,
    pub relative_degree: i64,
    pub proper: bool,
    pub strictly_proper: bool,
    pub stable: bool,
    pub minimum_phase: bool,
    /// `None` (JSON null) when G has a pole at s = 0: the DC gain is infinite.
    pub dc_gain: Option<f64>,
    /// Roots removed as common factors of numerator and denominator.
    pub cancelled: Vec<[f64; 2]>,
    /// Cancelled roots in the closed right half plane: hidden unstable modes.
    pub hidden_unstable: Vec<[f64; 2]>,
    /// [zero, pole] pairs within 0.1 % of each other that were not cancelled.
    pub near_cancellations: Vec<[[f64; 2]; 2]>,
}

pub fn analyze(g: &Tf) -> Analysis {
    Analysis {
        num: g.num(),
        den: g.den(),
        poles: roots_json(&g.poles()),
        zeros: roots_json(&g.zeros()),
        gain: g.gain(),
        relative_degree: g.relative_degree(),
        proper: g.is_proper(),
        strictly_proper: g.is_strictly_proper(),
        stable: g.is_stable(),
        minimum_phase: g.is_minimum_phase(),
        dc_gain: g.dc_gain(),
        cancelled: roots_json(g.cancelled()),
        hidden_unstable: roots_json(&g.hidden_unstable()),
        near_cancellations: g
            .near_cancellations()
            .iter()
            .map(|(z, p)| [[z.re, z.im], [p.re, p.im]])
            .collect(),
    }
}

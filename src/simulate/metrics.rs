//! Numbers that summarise the recovery after the fault.

use super::Traces;
use crate::design::Design;
use crate::poly::C64;
use serde::Serialize;

/// Numbers that summarise the recovery after the fault.
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct Metrics {
    pub max_error_compensated: f64,
    pub rms_error_compensated: f64,
    pub max_error_uncompensated: f64,
    pub rms_error_uncompensated: f64,
    /// A·s·|q(jω)(1+Q(jω)) − 1|·|G1(jω)| for r1 = A sin(ωt+φ) with model = plant
    /// (with Q = 0 and s = 1 the paper's (q − 1)G1r1); `None` otherwise.
    pub predicted_error_amplitude: Option<f64>,
    /// Amplitude at ω of y − y_nominal, fitted over the last period of r1.
    pub measured_error_amplitude: Option<f64>,
    /// max |d̂ − lost output| after the fault.
    pub max_estimate_error: f64,
    pub peak_u2: f64,
    pub peak_u2_time: f64,
    /// u2 just after the fault, u2(t_f+): the right limit, where q/G2's direct gain
    /// makes it jump; no sample shows it. `None` when the fault is at the horizon's end.
    pub u2_after_fault: Option<f64>,
    /// When the conditional trigger (`fault_when`) fired; `None` without one or when it never held.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub triggered_fault_time: Option<f64>,
    /// Total time the actuator spent at its limit, with a limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturated_time: Option<f64>,
    /// The detector's findings, with a detector.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection: Option<Detection>,
    /// The measurement noise's share of u2 and y after the fault, with noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseStats>,
    /// What the frequency view shows: peaks, and the unrecovered share at r1's ω.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency: Option<crate::freq::FrequencySummary>,
}

/// RMS after the fault of what the noise adds to u2 and y: measured (the run
/// against the same run without noise) and predicted for held white noise (the
/// discrete Lyapunov equation of the sampled loop); no prediction when the
/// loop is not linear after the fault (a saturating actuator).
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct NoiseStats {
    pub rms_u2_measured: f64,
    pub rms_u2_predicted: Option<f64>,
    pub rms_y_measured: f64,
    pub rms_y_predicted: Option<f64>,
}

/// What the detector found: |d̂| > H held for the dwell, declared.
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct Detection {
    /// t_d, the first declaration after the fault.
    pub detection_time: Option<f64>,
    /// t_d − t_f.
    pub detection_delay: Option<f64>,
    /// Declarations before the fault.
    pub false_alarms: usize,
    pub declarations: Vec<f64>,
    /// max |y − y_nominal| over the whole run, compensating always and on detection.
    pub max_error_always: f64,
    pub max_error_on_detection: f64,
}

pub(super) fn metrics(
    design: &Design,
    tr: &Traces,
    kf: usize,
    fault_time: Option<f64>,
    u2_after_fault: Option<f64>,
    linear: bool,
) -> Metrics {
    let n = tr.t.len();
    let after = kf + 1..n;
    let stats = |a: &[f64], b: &[f64]| {
        // A run the plan left out (a sweep point that does not read it).
        if a.len() < n || b.len() < n {
            return (0.0, 0.0);
        }
        let mut max = 0.0f64;
        let mut sq = 0.0;
        for k in after.clone() {
            let e = a[k] - b[k];
            max = max.max(e.abs());
            sq += e * e;
        }
        let cnt = after.len().max(1) as f64;
        (max, (sq / cnt).sqrt())
    };
    let (max_c, rms_c) = stats(&tr.y, &tr.y_nominal);
    let (max_u, rms_u) = stats(&tr.y_uncompensated, &tr.y_nominal);
    let (max_est, _) = stats(&tr.d_hat, &tr.lost);
    let (mut peak, mut peak_t) = (0.0f64, 0.0);
    for (k, v) in tr.u2.iter().enumerate() {
        if v.abs() > peak {
            peak = v.abs();
            peak_t = tr.t[k];
        }
    }
    let sc = &design.scenario;
    let sinus = design.r1.sinusoid();
    let predicted = match sinus {
        // A sinusoidal steady state of the lost output: a loss that lasts, in the linear loop.
        Some((a, w))
            if !design.mismatch_g1()
                && !design.mismatch_g2()
                && sc.fault_mode.is_loss()
                && linear =>
        {
            let q = design.q.freq_response(w);
            let qq = design.q_est.freq_response(w);
            let g1 = design.g1.freq_response(w);
            Some(a * sc.severity * (q * (C64::new(1.0, 0.0) + qq) - 1.0).norm() * g1.norm())
        }
        _ => None,
    };
    let measured = sinus.and_then(|(_, w)| {
        let period = 2.0 * std::f64::consts::PI / w;
        let t_end = tr.t[n - 1];
        let start = t_end - period;
        if fault_time.is_none_or(|tf| start <= tf) || start < 0.0 || tr.y_nominal.len() < n {
            return None;
        }
        let ks: Vec<usize> = (0..n).filter(|&k| tr.t[k] >= start).collect();
        let err: Vec<f64> = ks.iter().map(|&k| tr.y[k] - tr.y_nominal[k]).collect();
        let ts: Vec<f64> = ks.iter().map(|&k| tr.t[k]).collect();
        fit_amplitude(&ts, &err, w)
    });
    Metrics {
        max_error_compensated: max_c,
        rms_error_compensated: rms_c,
        max_error_uncompensated: max_u,
        rms_error_uncompensated: rms_u,
        predicted_error_amplitude: predicted,
        measured_error_amplitude: measured,
        max_estimate_error: max_est,
        peak_u2: peak,
        peak_u2_time: peak_t,
        u2_after_fault,
        triggered_fault_time: None,
        saturated_time: None,
        detection: None,
        noise: None,
        frequency: None,
    }
}

/// Least-squares a sin ωt + b cos ωt + c through the samples; returns √(a²+b²).
pub fn fit_amplitude(t: &[f64], v: &[f64], w: f64) -> Option<f64> {
    if t.len() < 4 {
        return None;
    }
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    // On a uniform grid sin and cos advance by one rotation per sample; the
    // rounding this accumulates over a period is far below what the fit resolves.
    let h = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
    let uniform = t
        .windows(2)
        .all(|p| ((p[1] - p[0]) - h).abs() <= 1e-9 * h.abs().max(1e-300));
    let (rs, rc) = (w * h).sin_cos();
    let (mut sn, mut cs) = (w * t[0]).sin_cos();
    for (k, (&ti, &vi)) in t.iter().zip(v).enumerate() {
        if !uniform || k % 256 == 0 {
            (sn, cs) = (w * ti).sin_cos();
        }
        let row = nalgebra::Vector3::new(sn, cs, 1.0);
        ata += row * row.transpose();
        atb += row * vi;
        (sn, cs) = (sn * rc + cs * rs, cs * rc - sn * rs);
    }
    let x = ata.lu().solve(&atb)?;
    Some((x[0] * x[0] + x[1] * x[1]).sqrt())
}

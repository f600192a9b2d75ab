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
    /// Why there is no prediction, when there is none: it applies only to a
    /// sinusoidal steady state that exists and is reached by the horizon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prediction_note: Option<String>,
    /// Amplitude at ω of y − y_nominal, fitted over the last period of r1.
    pub measured_error_amplitude: Option<f64>,
    /// max |d̂ − lost output| after the fault.
    pub max_estimate_error: f64,
    /// The three maxima above read off the samples alone: the maxima above are
    /// over continuous time (the right limit at the fault, the peaks between
    /// samples) where `maxima_note` is `None`, and equal to these otherwise.
    #[serde(default)]
    pub max_error_compensated_sampled: f64,
    #[serde(default)]
    pub max_error_uncompensated_sampled: f64,
    #[serde(default)]
    pub max_estimate_error_sampled: f64,
    /// Why the maxima are read off the samples only, when they are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maxima_note: Option<String>,
    /// sup |u2| (the command) over continuous time, the right limit u2(t_f+)
    /// included, which no sample shows; over the samples and that right limit
    /// where `maxima_note` says so. At `peak_u2_time` (t_f for the right limit).
    pub peak_u2: f64,
    pub peak_u2_time: f64,
    /// max |u2| over the samples alone, beside [`Metrics::peak_u2`].
    #[serde(default)]
    pub peak_u2_sampled: f64,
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
            if e.abs() > max {
                max = e.abs();
            }
            sq += e * e;
        }
        let cnt = after.len().max(1) as f64;
        (max, (sq / cnt).sqrt())
    };
    let (max_c, rms_c) = stats(&tr.y, &tr.y_nominal);
    let (max_u, rms_u) = stats(&tr.y_uncompensated, &tr.y_nominal);
    let (max_est, _) = stats(&tr.d_hat, &tr.lost);
    let (mut peak, mut peak_t) = (0.0f64, 0.0);
    for k in 0..tr.u2.len().min(n) {
        if tr.u2[k].abs() > peak {
            peak = tr.u2[k].abs();
            peak_t = tr.t[k];
        }
    }
    let sampled_peak = peak;
    // q/G2's direct gain makes u2 jump at the fault: its right limit is a value u2 takes.
    if let (Some(u), Some(tf)) = (u2_after_fault, fault_time) {
        if u.abs() > peak {
            (peak, peak_t) = (u.abs(), tf);
        }
    }
    let sinus = design.r1.sinusoid();
    // The amplitude and offset of y − y_nominal over the period that ends `back` periods before the horizon.
    let fit_period = |back: f64| {
        let (_, w) = sinus?;
        let period = 2.0 * std::f64::consts::PI / w;
        let t_end = tr.t[n - 1];
        let (start, end) = (t_end - (back + 1.0) * period, t_end - back * period);
        if fault_time.is_none_or(|tf| start <= tf) || start < 0.0 || tr.y_nominal.len() < n {
            return None;
        }
        // The samples in [start, end]: t is increasing, so two binary searches.
        let ks = tr.t.partition_point(|&t| t < start)..tr.t.partition_point(|&t| t <= end);
        let err: Vec<f64> = ks.clone().map(|k| tr.y[k] - tr.y_nominal[k]).collect();
        fit_sinusoid(&tr.t[ks], &err, w)
    };
    let last = fit_period(0.0);
    let measured = last.map(|f| f.0);
    let (predicted, prediction_note) = match prediction(design, fault_time, linear)
        .and_then(|p| last.and_then(|l| unsettled(l, || fit_period(1.0), &tr.y_nominal)).map_or(Ok(p), Err))
    {
        Ok(p) => (Some(p), None),
        Err(why) => (None, Some(why)),
    };
    Metrics {
        max_error_compensated: max_c,
        rms_error_compensated: rms_c,
        max_error_uncompensated: max_u,
        rms_error_uncompensated: rms_u,
        predicted_error_amplitude: predicted,
        prediction_note,
        measured_error_amplitude: measured,
        max_estimate_error: max_est,
        max_error_compensated_sampled: max_c,
        max_error_uncompensated_sampled: max_u,
        max_estimate_error_sampled: max_est,
        maxima_note: None,
        peak_u2: peak,
        peak_u2_time: peak_t,
        peak_u2_sampled: sampled_peak,
        u2_after_fault,
        triggered_fault_time: None,
        saturated_time: None,
        detection: None,
        noise: None,
        frequency: None,
    }
}

use crate::factored::short;

/// Why the run has not reached its sinusoidal steady state, if it has not:
/// the last period's error (amplitude, offset) is offset from zero (r1 has
/// none), or its amplitude moves from the period before, by more than 1e-3 of
/// the amplitude, and by more than 1e-9 of the signals' size (below which the
/// error is rounding: q = 1 recovers exactly). A slow mode still dying out (a
/// pole at −0.005) shows as such an offset or drift.
fn unsettled(
    (a, c): (f64, f64),
    before: impl FnOnce() -> Option<(f64, f64)>,
    y_nominal: &[f64],
) -> Option<String> {
    let floor = || 1e-9 * y_nominal.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if c.abs() > 1e-3 * a && c.abs() > floor() {
        return Some(format!(
            "y − y_nominal has not settled by the horizon: over the last period it is offset by {} beside an \
             amplitude of {} (a slow mode still dying out); extend t_end",
            short(c),
            short(a)
        ));
    }
    let (b, _) = before()?;
    let drift = (a - b).abs();
    (drift > 1e-3 * a.max(b) && drift > floor()).then(|| {
        format!(
            "y − y_nominal has not settled by the horizon: its amplitude over the last period ({}) differs \
             from the period before ({}) by {} %; extend t_end",
            short(a),
            short(b),
            short(100.0 * drift / a.max(b))
        )
    })
}

/// The steady amplitude of y − y_nominal for r1 = A sin(ωt+φ), model = plant:
/// A·severity·|q(jω)(1+Q(jω)) − 1|·|G1(jω)| (the paper's (q − 1)G1r1 with Q = 0,
/// severity 1). It applies to a lasting loss in the linear loop whose blocks
/// are stable; [`metrics`] then checks that the run has reached it.
fn prediction(design: &Design, fault_time: Option<f64>, linear: bool) -> Result<f64, String> {
    let sc = &design.scenario;
    let Some((a, w)) = design.r1.sinusoid() else {
        return Err("r1 is not a single sinusoid".into());
    };
    if design.mismatch_g1() || design.mismatch_g2() {
        return Err("the real plant differs from the model".into());
    }
    if !sc.fault_mode.is_loss() || !linear {
        return Err("the fault is not a lasting loss in the linear loop".into());
    }
    if fault_time.is_none() {
        return Err("no fault within the horizon".into());
    }
    let blocks = [("G1", &design.g1), ("G2", &design.g2), ("q", &design.q), ("Q", &design.q_est)];
    for (name, g) in blocks {
        for p in g.poles() {
            if p.re >= 0.0 {
                return Err(format!(
                    "{name} has a pole at {} (not in the left half-plane): y − y_nominal has no steady state",
                    crate::design::list(&[p])
                ));
            }
        }
    }
    // The compensator q/G2 has G2's zeros as its poles: one in the right half
    // plane makes u2 grow after the fault, with no steady state to predict.
    if let Some(z) = design.g2.zeros().into_iter().find(|z| z.re >= 0.0) {
        return Err(format!(
            "G2 has a zero at {} (not in the left half-plane): q/G2 is unstable, so u2 and y have no steady state after the fault",
            crate::design::list(&[z])
        ));
    }
    let q = design.q.freq_response(w);
    let qq = design.q_est.freq_response(w);
    let g1 = design.g1.freq_response(w);
    Ok(a * sc.severity * (q * (C64::new(1.0, 0.0) + qq) - 1.0).norm() * g1.norm())
}

/// Least-squares a sin ωt + b cos ωt + c through the samples; returns √(a²+b²).
pub fn fit_amplitude(t: &[f64], v: &[f64], w: f64) -> Option<f64> {
    fit_sinusoid(t, v, w).map(|f| f.0)
}

/// [`fit_amplitude`]'s amplitude √(a²+b²) and offset c.
fn fit_sinusoid(t: &[f64], v: &[f64], w: f64) -> Option<(f64, f64)> {
    if t.len() < 4 {
        return None;
    }
    // On a uniform grid sin and cos advance by one rotation per sample; the
    // rounding this accumulates over a period is far below what the fit resolves.
    let h = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
    let tol = 1e-9 * h.abs().max(1e-300);
    let mut uniform = true;
    for k in 1..t.len() {
        uniform &= ((t[k] - t[k - 1]) - h).abs() <= tol;
    }
    let (rs, rc) = (w * h).sin_cos();
    let (mut sn, mut cs) = (w * t[0]).sin_cos();
    // AᵀA and Aᵀv for the rows (sin, cos, 1), entry by entry in plain
    // scalars (nalgebra's small products are calls in the page's wasm).
    let (mut ss, mut sc, mut s1, mut cc, mut c1, mut n1) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sv, mut cv, mut v1) = (0.0, 0.0, 0.0);
    for k in 0..t.len().min(v.len()) {
        if !uniform || k % 256 == 0 {
            (sn, cs) = (w * t[k]).sin_cos();
        }
        let vi = v[k];
        (ss, sc, s1) = (ss + sn * sn, sc + sn * cs, s1 + sn);
        (cc, c1, n1) = (cc + cs * cs, c1 + cs, n1 + 1.0);
        (sv, cv, v1) = (sv + sn * vi, cv + cs * vi, v1 + vi);
        (sn, cs) = (sn * rc + cs * rs, cs * rc - sn * rs);
    }
    let ata = nalgebra::Matrix3::new(ss, sc, s1, sc, cc, c1, s1, c1, n1);
    let atb = nalgebra::Vector3::new(sv, cv, v1);
    let x = ata.lu().solve(&atb)?;
    Some(((x[0] * x[0] + x[1] * x[1]).sqrt(), x[2]))
}

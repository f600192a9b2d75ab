//! Scripts that rebuild a scenario's loop with another tool's own functions:
//! python-control (`tf`, `interconnect`, `forced_response`) and MATLAB's
//! Control System Toolbox (`tf`, `connect`, `lsim`), and plot Figure 4.
//! `ftc export --format python|matlab`, and the page's export buttons.
//!
//! The script simulates piece by piece between events (the fault, every
//! reference step), from each piece's end state, so a step or the fault
//! between samples is taken at its time; inside a piece the tool's own
//! interpolation of the input holds (about 1e-7 here, the tool's accuracy).

use crate::decimal::debug;
use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::{FaultMode, Scenario};
use crate::signal::{Basis, Signal};
use crate::tf::Tf;

/// The fields a script cannot carry yet: the loop beyond the paper's.
fn unsupported(sc: &Scenario) -> Option<(&'static str, &'static str)> {
    let d = Scenario::default();
    for (field, what) in [
        ("fault_when", "a conditional trigger"),
        ("u2_limit", "an actuator limit"),
        ("detect_threshold", "a detector"),
        ("noise_rms", "measurement noise"),
    ] {
        if sc.get(field) != d.get(field) {
            return Some((field, what));
        }
    }
    None
}

fn check(design: &Design) -> Result<()> {
    // With the real G2 off the model, both copies of G2 stay in the estimator, and
    // direct terms in G2 and q/G2 close an algebraic loop the tools refuse.
    if design.mismatch_g2()
        && !design.plant_g2.is_strictly_proper()
        && !design.compensator.is_strictly_proper()
    {
        return Err(Error::new(
            ErrorKind::Design,
            "with the real G2 differing from the model, its direct term and q/G2's close an algebraic loop that \
             python-control's interconnect and MATLAB's connect refuse: make q or the real G2 strictly proper to export",
        )
        .in_field("plant_g2"));
    }
    match unsupported(&design.scenario) {
        Some((field, what)) => {
            // Said with the field's visible label; a menu is set, not cleared.
            let label = crate::scenario::find_field(field).map_or(field, |f| f.label);
            let fix = match field {
                "noise_rms" => format!("set {label} to 0 to export"),
                _ => format!("empty {label} to export"),
            };
            Err(Error::new(
                ErrorKind::Design,
                format!(
                    "the script export rebuilds the loop without switching or noise (every fault mode, a repair, \
                     mismatch, Q); {what} is not exported yet: {fix}"
                ),
            )
            .in_field(field))
        }
        None => Ok(()),
    }
}

/// The estimator's input e = G1u1 + G2u2 − y: with the real G2 off the model
/// both copies of G2; with them equal G2u2 − y is minus plant 1's share of y,
/// so no copy of G2 is needed (nor the algebraic loop through its direct term).
const ESTIMATOR_TWO_COPIES: &str =
    "        ct.tf(G2, inputs=\"u2\", outputs=\"y2m\", name=\"model2\"),
        ct.summing_junction(inputs=[\"y1m\", \"y2m\", \"-y\"], output=\"e\", name=\"sum_e\"),";
const ESTIMATOR_ONE_COPY: &str =
    "        # G2's model is the real plant: G2 u2 - y is minus plant 1's share of y.
        ct.summing_junction(inputs=[\"y1m\", \"-y1o\", \"-f\"], output=\"e\", name=\"sum_e\"),";

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|&x| debug(x).to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The smooth part of a reference as an expression in `t`, in the syntax of
/// the target (`np.` for numpy), and its steps.
fn smooth(sig: &Signal, np: &str) -> (String, Vec<(f64, f64)>) {
    let mut parts = Vec::new();
    let mut steps = Vec::new();
    for &(k, b) in &sig.terms {
        match b {
            Basis::One => parts.push(debug(k).to_string()),
            Basis::Ramp => parts.push(format!("{}*t", debug(k))),
            Basis::Sin(w, p) => parts.push(format!("{}*{np}sin({}*t + {})", debug(k), debug(w), debug(p))),
            Basis::Exp(a) => parts.push(format!("{}*{np}exp({}*t)", debug(k), debug(a))),
            Basis::Step(t0) => steps.push((t0, k)),
        }
    }
    if parts.is_empty() {
        parts.push("0.0".into());
    }
    // 0*t keeps the value an array of t's shape when it is a constant.
    (format!("{} + 0*t", parts.join(" + ")), steps)
}

struct Parts {
    header: String,
    blocks: Vec<(&'static str, Tf)>,
    actuator: f64,
    output: f64,
    r1: (String, Vec<(f64, f64)>),
    r2: (String, Vec<(f64, f64)>),
    /// What the fault adds to y while it lasts, level + slope (t − t_f); a
    /// stuck output adds plant 1's output at t_f, which the script reads then.
    level: f64,
    slope: f64,
    stuck: bool,
}

fn parts(design: &Design, np: &str) -> Parts {
    let sc = &design.scenario;
    let sev = sc.severity;
    Parts {
        header: format!("#{}", sc.to_fragment()),
        blocks: vec![
            ("G1", design.g1.clone()),
            ("G2", design.g2.clone()),
            ("G1_real", design.plant_g1.clone()),
            ("G2_real", design.plant_g2.clone()),
            ("q", design.q.clone()),
            ("Q", design.q_est.clone()),
        ],
        actuator: if sc.fault_mode == FaultMode::ActuatorLoss {
            1.0 - sev
        } else {
            1.0
        },
        output: match sc.fault_mode {
            FaultMode::OutputLoss => 1.0 - sev,
            FaultMode::Stuck => 0.0,
            _ => 1.0,
        },
        r1: smooth(&design.r1, np),
        r2: smooth(&design.r2, np),
        level: if sc.fault_mode == FaultMode::Bias { sc.fault_value } else { 0.0 },
        slope: if sc.fault_mode == FaultMode::Drift { sc.fault_value } else { 0.0 },
        stuck: sc.fault_mode == FaultMode::Stuck,
    }
}

fn pairs(v: &[(f64, f64)], open: &str, close: &str, sep: &str) -> String {
    v.iter()
        .map(|&(a, b)| format!("{open}{}{sep} {}{close}", debug(a), debug(b)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// MATLAB rows `[t0, amount; ...]`, or an empty 0-by-2 matrix.
fn rows(v: &[(f64, f64)]) -> String {
    if v.is_empty() {
        return "zeros(0, 2)".into();
    }
    let r: Vec<String> = v.iter().map(|&(a, b)| format!("{}, {}", debug(a), debug(b))).collect();
    format!("[{}]", r.join("; "))
}

/// A python-control script; run as `python script.py [traces.csv]`.
///
/// Long because it is the script's text, in the order the script reads.
pub fn python(design: &Design) -> Result<String> {
    check(design)?;
    let sc = &design.scenario;
    let p = parts(design, "np.");
    let mut s = String::new();
    s.push_str(&format!(
        r#""""The loop of ftc-playground's scenario {header}, rebuilt with python-control.

Plant y = G1 u1 + G2 u2; the estimator d_hat = (1+Q)(G1 u1 + G2 u2 - y) (Theorem 3.1);
the compensator u2 = r2 + (q/G2) d_hat (eq. 35). Plant 1 fails for t_f < t <= t_r.
Run: python this.py [traces.csv]   (writes t,y,d_hat,u2 and figure4.png)
"""
import sys

import control as ct
import matplotlib
import numpy as np

if __name__ == "__main__" and len(sys.argv) > 1:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

# Transfer functions, highest power first (python-control's order).
"#,
        header = p.header
    ));
    for (name, g) in &p.blocks {
        s.push_str(&format!(
            "{name} = ct.tf([{}], [{}])\n",
            list(&g.num()),
            list(&g.den())
        ));
    }
    s.push_str(&format!(
        r#"K = q / G2  # the compensator q/G2 of eq. (35), proper by the choice of q

T_F, T_R, T_END, DT = {tf}, {tr}, {t_end}, {dt}  # T_R: the repair
ACTUATOR, OUTPUT = {act}, {out}  # plant 1's input and output gains while faulted (severity {sev})
# While faulted, y gains F_LEVEL + F_SLOPE (t - T_F); a stuck output (F_STUCK) plant 1's output at T_F.
F_LEVEL, F_SLOPE, F_STUCK = {level}, {slope}, {stuck}


def r1_smooth(t):
    return {r1}


def r2_smooth(t):
    return {r2}


R1_STEPS = [{s1}]  # (t0, amount): amount * step(t - t0), 1 from t0 on
R2_STEPS = [{s2}]


def loop(faulted):
    """The loop in one mode; inputs r1, r2 and the fault's signal f; the blocks are the same in both modes."""
    a, o = (ACTUATOR, OUTPUT) if faulted else (1.0, 1.0)
    blocks = [
        ct.tf([a], [1], inputs="u1", outputs="u1a", name="actuator"),
        ct.tf(G1_real, inputs="u1a", outputs="y1", name="plant1"),
        ct.tf([o], [1], inputs="y1", outputs="y1o", name="output"),
        ct.tf(G1, inputs="u1", outputs="y1m", name="model1"),
        ct.tf(G2_real, inputs="u2", outputs="y2", name="plant2"),
        ct.summing_junction(inputs=["y1o", "y2", "f"], output="y", name="sum_y"),
{estimator}
        ct.tf(Q, inputs="e", outputs="qe", name="Q"),
        ct.summing_junction(inputs=["e", "qe"], output="d_hat", name="sum_d"),
        ct.tf(K, inputs="d_hat", outputs="uc", name="compensator"),
        ct.summing_junction(inputs=["r2", "uc"], output="u2", name="sum_u2"),
        ct.summing_junction(inputs=["r1"], output="u1", name="sum_u1"),
    ]
    return ct.interconnect(blocks, inputs=["r1", "r2", "f"], outputs=["y", "d_hat", "u2", "y2", "y1"])


def levels(steps, t):
    """The step part of a reference at t: right-continuous, 1 from t0 on."""
    return sum(k for t0, k in steps if t >= t0)


def simulate():
    n = int(np.floor(T_END / DT * (1 + 4 * np.finfo(float).eps))) + 1
    t = np.arange(n) * DT
    modes = {{False: loop(False), True: loop(True)}}
    events = sorted({{t0 for t0, _ in R1_STEPS + R2_STEPS if 0 < t0 < T_END}} | {{e for e in (T_F, T_R) if 0 < e < T_END}})
    edges = [0.0] + events + [T_END]
    states = np.zeros((modes[False].nstates, n))
    x = np.zeros(modes[False].nstates)
    level = F_LEVEL
    for a, b in zip(edges, edges[1:]):
        # Inside (a, b): the mode and the step levels just after a.
        faulted = T_F <= a < T_R
        sys_ = modes[faulted]
        lv = (levels(R1_STEPS, a), levels(R2_STEPS, a))
        if F_STUCK and a == T_F:
            # The stuck sensor holds plant 1's output at the fault's instant.
            h = modes[False]
            level = h.C[4] @ x + h.D[4] @ np.array([r1_smooth(a) + lv[0], r2_smooth(a) + lv[1], 0.0])

        def go(tt, x0):
            f = (level + F_SLOPE * (tt - T_F)) * faulted
            u = np.vstack([r1_smooth(tt) + lv[0], r2_smooth(tt) + lv[1], f])
            return ct.forced_response(sys_, tt, u, X0=x0, return_x=True).states

        # forced_response takes evenly spaced times: a to the first sample, the
        # samples, the last sample to b, each its own call.
        inside = np.flatnonzero((t > a) & (t < b))
        if inside.size:
            i0, i1 = inside[0], inside[-1]
            x = go(np.array([a, t[i0]]), x)[:, -1]
            if i1 > i0:
                xs = go(t[i0:i1 + 1], x)
                states[:, i0:i1 + 1] = xs
                x = xs[:, -1]
            else:
                states[:, i0] = x
            x = go(np.array([t[i1], b]), x)[:, -1]
        else:
            x = go(np.array([a, b]), x)[:, -1]
        states[:, np.flatnonzero(t == b)] = x[:, None]
    # Each sample from its state: the fault acts for t_f < t <= t_r, a step from t0 on.
    out = np.zeros((5, n))
    for j, tj in enumerate(t):
        faulted = T_F < tj <= T_R
        sys_ = modes[faulted]
        f = (level + F_SLOPE * (tj - T_F)) * faulted
        u = np.array([r1_smooth(tj) + levels(R1_STEPS, tj), r2_smooth(tj) + levels(R2_STEPS, tj), f])
        out[:, j] = sys_.C @ states[:, j] + sys_.D @ u
    return t, out


if __name__ == "__main__":
    t, (y, d_hat, u2, g2u2, _) = simulate()
    if len(sys.argv) > 1:
        np.savetxt(sys.argv[1], np.column_stack([t, y, d_hat, u2]), delimiter=",", header="t,y,d_hat,u2", comments="")
    plt.figure(figsize=(8, 3))
    plt.plot(t, y, label="y")
    plt.plot(t, g2u2, "--", label="G2u2")
    if T_F <= T_END:
        plt.axvline(T_F, color="tab:red", ls=":", label="fault")
    plt.xlabel("t [s]")
    plt.title("Fig. 4: fault at t_f, y and G2u2")
    plt.legend()
    plt.tight_layout()
    plt.savefig("figure4.png", dpi=120)
    if len(sys.argv) == 1:
        plt.show()
"#,
        tf = debug(sc.fault_time),
        tr = sc.repair_time.map_or("np.inf".into(), |r| debug(r).to_string()),
        t_end = debug(sc.t_end),
        dt = debug(sc.dt),
        act = debug(p.actuator),
        out = debug(p.output),
        sev = debug(sc.severity),
        level = debug(p.level),
        slope = debug(p.slope),
        stuck = if p.stuck { "True" } else { "False" },
        estimator = if design.mismatch_g2() {
            ESTIMATOR_TWO_COPIES
        } else {
            ESTIMATOR_ONE_COPY
        },
        r1 = p.r1.0,
        r2 = p.r2.0,
        s1 = pairs(&p.r1.1, "(", ")", ","),
        s2 = pairs(&p.r2.1, "(", ")", ","),
    ));
    Ok(s)
}

/// A MATLAB script (Control System Toolbox).
///
/// Long because it is the script's text, in the order the script reads.
pub fn matlab(design: &Design) -> Result<String> {
    check(design)?;
    let sc = &design.scenario;
    let p = parts(design, "");
    let mut s = String::new();
    s.push_str(&format!(
        "% The loop of ftc-playground's scenario {}, rebuilt with the Control System Toolbox.\n\
         % Plant y = G1 u1 + G2 u2; estimator d_hat = (1+Q)(G1 u1 + G2 u2 - y) (Theorem 3.1);\n\
         % compensator u2 = r2 + (q/G2) d_hat (eq. 35). Plant 1 fails for t_f < t <= t_r.\n\n",
        p.header
    ));
    for (name, g) in &p.blocks {
        s.push_str(&format!(
            "{name} = tf([{}], [{}]);\n",
            list(&g.num()),
            list(&g.den())
        ));
    }
    s.push_str(&format!(
        "K = minreal(q / G2);  % the compensator q/G2 of eq. (35)\n\n\
         T_F = {tf}; T_R = {tr}; T_END = {t_end}; DT = {dt};  % T_R: the repair\n\
         ACTUATOR = {act}; OUTPUT = {out};  % plant 1's input and output gains while faulted\n\
         % While faulted, y gains F_LEVEL + F_SLOPE (t - T_F); a stuck output (F_STUCK) plant 1's output at T_F.\n\
         F_LEVEL = {level}; F_SLOPE = {slope}; F_STUCK = {stuck};\n\
         r1_smooth = @(t) {r1};\n\
         r2_smooth = @(t) {r2};\n\
         R1_STEPS = {s1};  % rows (t0, amount): amount * step(t - t0)\n\
         R2_STEPS = {s2};\n\n\
         healthy = ftc_loop(G1, G2, G1_real, G2_real, Q, K, 1, 1);\n\
         faulted = ftc_loop(G1, G2, G1_real, G2_real, Q, K, ACTUATOR, OUTPUT);\n\
         n = floor(T_END / DT * (1 + 4 * eps)) + 1;\n\
         t = (0:n-1)' * DT;\n\
         edges = unique([0; R1_STEPS(:, 1); R2_STEPS(:, 1); T_F; T_R; T_END]);\n\
         edges = edges(edges >= 0 & edges <= T_END);\n\
         states = zeros(n, order(healthy));\n\
         x = zeros(order(healthy), 1);\n\
         level = F_LEVEL;\n\
         for i = 1:numel(edges) - 1\n\
         \x20   a = edges(i); b = edges(i + 1);\n\
         \x20   % Inside (a, b): the mode and the step levels just after a.\n\
         \x20   on = a >= T_F && a < T_R;\n\
         \x20   if on\n\
         \x20       sys = faulted;\n\
         \x20   else\n\
         \x20       sys = healthy;\n\
         \x20   end\n\
         \x20   lv = [sum(R1_STEPS(R1_STEPS(:, 1) <= a, 2)), sum(R2_STEPS(R2_STEPS(:, 1) <= a, 2))];\n\
         \x20   if F_STUCK && a == T_F\n\
         \x20       % The stuck sensor holds plant 1's output at the fault's instant.\n\
         \x20       hc = healthy.C;\n\
         \x20       hd = healthy.D;\n\
         \x20       level = hc(5, :) * x + hd(5, :) * [r1_smooth(a) + lv(1); r2_smooth(a) + lv(2); 0];\n\
         \x20   end\n\
         \x20   fsig = @(tt) (level + F_SLOPE * (tt - T_F)) * on;\n\
         \x20   % lsim takes evenly spaced times: a to the first sample, the samples, the last sample to b.\n\
         \x20   inside = find(t > a & t < b);\n\
         \x20   if isempty(inside)\n\
         \x20       x = ftc_step(sys, [a; b], x, lv, r1_smooth, r2_smooth, fsig);\n\
         \x20   else\n\
         \x20       x = ftc_step(sys, [a; t(inside(1))], x, lv, r1_smooth, r2_smooth, fsig);\n\
         \x20       [x, xs] = ftc_step(sys, t(inside), x, lv, r1_smooth, r2_smooth, fsig);\n\
         \x20       states(inside, :) = xs;\n\
         \x20       x = ftc_step(sys, [t(inside(end)); b], x, lv, r1_smooth, r2_smooth, fsig);\n\
         \x20   end\n\
         \x20   states(t == b, :) = repmat(x', nnz(t == b), 1);\n\
         end\n\
         % Each sample from its state: the fault acts for t_f < t <= t_r, a step from t0 on.\n\
         out = zeros(n, 5);\n\
         for j = 1:n\n\
         \x20   on = t(j) > T_F && t(j) <= T_R;\n\
         \x20   if on\n\
         \x20       sys = faulted;\n\
         \x20   else\n\
         \x20       sys = healthy;\n\
         \x20   end\n\
         \x20   u = [r1_smooth(t(j)) + sum(R1_STEPS(R1_STEPS(:, 1) <= t(j), 2)); r2_smooth(t(j)) + sum(R2_STEPS(R2_STEPS(:, 1) <= t(j), 2)); (level + F_SLOPE * (t(j) - T_F)) * on];\n\
         \x20   out(j, :) = (sys.C * states(j, :)' + sys.D * u)';\n\
         end\n\n\
         figure;\n\
         plot(t, out(:, 1), t, out(:, 4), '--');\n\
         hold on;\n\
         xline(T_F, ':r');\n\
         xlabel('t [s]');\n\
         title('Fig. 4: fault at t_f, y and G2u2');\n\
         legend('y', 'G2u2', 'fault');\n\n\
         function [x, xs] = ftc_step(sys, tt, x0, lv, r1_smooth, r2_smooth, fsig)\n\
         % The states over the evenly spaced times tt from x0, the step levels lv held.\n\
         \x20   u = [r1_smooth(tt) + lv(1), r2_smooth(tt) + lv(2), fsig(tt)];\n\
         \x20   if numel(tt) == 1\n\
         \x20       xs = x0';\n\
         \x20   else\n\
         \x20       [~, ~, xs] = lsim(sys, u, tt - tt(1), x0);\n\
         \x20   end\n\
         \x20   x = xs(end, :)';\n\
         end\n\n\
         function sys = ftc_loop(G1, G2, G1_real, G2_real, Q, K, a, o)\n\
         % The loop in one mode; inputs r1, r2, f; outputs y, d_hat, u2, G2u2, y1.\n\
         \x20   act = tf(a); act.InputName = 'u1'; act.OutputName = 'u1a';\n\
         \x20   P1 = G1_real; P1.InputName = 'u1a'; P1.OutputName = 'y1';\n\
         \x20   out = tf(o); out.InputName = 'y1'; out.OutputName = 'y1o';\n\
         \x20   M1 = G1; M1.InputName = 'u1'; M1.OutputName = 'y1m';\n\
         \x20   P2 = G2_real; P2.InputName = 'u2'; P2.OutputName = 'y2';\n\
         \x20   M2 = G2; M2.InputName = 'u2'; M2.OutputName = 'y2m';\n\
         \x20   Qb = Q; Qb.InputName = 'e'; Qb.OutputName = 'qe';\n\
         \x20   Kb = K; Kb.InputName = 'd_hat'; Kb.OutputName = 'uc';\n\
         \x20   s_y = sumblk('y = y1o + y2 + f');\n\
         \x20   s_e = sumblk('{sum_e}');\n\
         \x20   s_d = sumblk('d_hat = e + qe');\n\
         \x20   s_u2 = sumblk('u2 = r2 + uc');\n\
         \x20   s_u1 = sumblk('u1 = r1');\n\
         \x20   % Simplify false: every state stays, so a state carries across the fault.\n\
         \x20   opts = connectOptions('Simplify', false);\n\
         \x20   sys = connect(act, P1, out, M1, P2, M2, Qb, Kb, s_y, s_e, s_d, s_u2, s_u1, {{'r1', 'r2', 'f'}}, {{'y', 'd_hat', 'u2', 'y2', 'y1'}}, opts);\n\
         \x20   sys = ss(sys);\n\
         end\n",
        tf = debug(sc.fault_time),
        t_end = debug(sc.t_end),
        dt = debug(sc.dt),
        act = debug(p.actuator),
        out = debug(p.output),
        sum_e = if design.mismatch_g2() { "e = y1m + y2m - y" } else { "e = y1m - y1o - f" },
        tr = sc.repair_time.map_or("Inf".into(), |r| debug(r).to_string()),
        level = debug(p.level),
        slope = debug(p.slope),
        stuck = if p.stuck { "true" } else { "false" },
        r1 = p.r1.0,
        r2 = p.r2.0,
        s1 = rows(&p.r1.1),
        s2 = rows(&p.r2.1),
    ));
    Ok(s)
}

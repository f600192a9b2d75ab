"""An independent reference for `ftc simulate`: python-control + scipy's solve_ivp.

For each scenario below the loop of FIGURE1.md is built again from its transfer
functions, written here as polynomials (never parsed by the crate, never taken from
its output), with python-control's `interconnect`, once per mode (healthy or faulted,
compensation on or off). scipy's solve_ivp (DOP853, rtol 1e-12, atol 1e-14) integrates
it piece by piece between events (every reference step, the fault), with the
references evaluated exactly inside each piece, and every trace of
`ftc simulate --format json` the reference computes is compared at every sample:

    y, d_hat, u2, g1u1, g2u2, lost, r1, r2, u1   the run with the fault at t_f
    y_nominal, d_hat_normal                       the plant normal throughout
    y_uncompensated                               the fault at t_f, compensation off
    d_hat_broken                                  the plant broken from t = 0

Conventions (README, "Writing expressions"): the fault acts for t > t_f, so the sample
at t_f shows the left limit; a step is right-continuous (1 from t0 on); the states are
continuous across every event, the outputs' direct terms take the mode and the step
levels at the sample's own time.

Run by `bash .ci/x test` through pytest (test_crosscheck.py), and by `bash .ci/x bench`:

    python crosscheck.py [--ftc BIN] [SCENARIO ...]     prints the errors, exits 1 on a failure
"""
import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from functools import reduce

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-12, 1e-14
# The bound, per trace: |ftc - reference| <= BOUND * max(1, max |reference|) at every sample.
# Absolute for signals of order one; relative to the trace's largest magnitude for large ones
# (u2 reaches about -75 right after an output loss, q/G2 having a direct gain of 100), because
# both sides carry errors in proportion to the signal's scale: solve_ivp's rtol is relative to
# the states, and rounding in the crate's e^{M dt} steps is relative to them too. Both are
# around 1e-13 of the scale, so 1e-9 leaves a margin of about 1000 and still catches any
# modelling error (a wrong mode, a step or the fault off by one sample, a lost term).
BOUND = 1e-9
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def P(*factors):
    """The product of polynomials, highest power first (python-control's order)."""
    return reduce(np.polymul, [np.atleast_1d(np.asarray(f, float)) for f in factors], np.array([1.0]))


PAPER_G1 = (P([1, 3]), P([1, 1], [1, 2]))  # (s+3)/((s+1)(s+2))
PAPER_G2 = (P([1, 6]), P([1, 4], [1, 5]))  # (s+6)/((s+4)(s+5))
PAPER_Q = (P(1), P([0.01, 1]))  # 1/(0.01s+1)
ZERO = (P(0), P(1))
W = 0.4 * np.pi  # the paper's references: sin(0.4 pi t)


@dataclass
class Scenario:
    name: str
    about: str
    flags: list  # for `ftc simulate`; what they leave out is the paper's example
    r1: object  # the smooth part of r1(t), a function of t
    r2: object
    steps1: list = field(default_factory=list)  # (t0, amount): amount * step(t - t0) in r1
    steps2: list = field(default_factory=list)
    g1: tuple = PAPER_G1  # (num, den) of the model
    g2: tuple = PAPER_G2
    plant_g1: tuple = None  # the real plants; None: the model
    plant_g2: tuple = None
    q: tuple = PAPER_Q
    Q: tuple = ZERO
    fault_mode: str = "output-loss"
    severity: float = 1.0
    t_f: float = 10.0
    t_end: float = 20.0
    dt: float = 0.001


# r1 of scenario "many_steps": 20 steps at irregular times, between samples and on them,
# two inside one sample interval, one at t = 0, one at the fault, one at t_end, and one
# after t_end that must never act.
MANY = [(0.0, 1.0), (0.37, -0.5), (0.5, 0.75), (0.8555, -1.2), (1.2345678, 0.3), (1.99, 0.9),
        (2.0, -0.45), (2.005, 0.6), (2.5, -0.8), (3.14159, 1.1), (3.7, -0.35), (4.0, 0.5),
        (4.0001, -0.65), (5.55, 0.4), (6.0, -1.0), (6.789, 0.85), (7.25, -0.2), (8.125, 0.55),
        (9.0, -0.7), (10.0, 0.25), (12.0, 5.0)]


def steps_text(steps):
    return " + ".join(f"{a}*step(t-{t0})" for t0, a in steps)


SCENARIOS = [
    Scenario(
        "mismatch_actuator",
        "both plants differ from the model, Q != 0, step plus sinusoids, 70 % actuator loss between samples",
        ["--plant-g1", "1.3(s+3)/((s+1)(s+2.5))", "--plant-g2", "1.1(s+6)/((s+4)(s+5))",
         "--q", "1/(0.05s+1)", "--Q", "0.5/(s+10)", "--r1", "step(t-1) + 0.3*sin(2t)", "--r2", "0.5*cos(t)",
         "--fault-mode", "actuator-loss", "--severity", "0.7", "--fault-time", "4.3", "--t-end", "8", "--dt", "0.01"],
        r1=lambda t: 0.3 * np.sin(2 * t), steps1=[(1.0, 1.0)], r2=lambda t: 0.5 * np.cos(t),
        plant_g1=(P(1.3, [1, 3]), P([1, 1], [1, 2.5])), plant_g2=(P(1.1, [1, 6]), P([1, 4], [1, 5])),
        q=(P(1), P([0.05, 1])), Q=(P(0.5), P([1, 10])),
        fault_mode="actuator-loss", severity=0.7, t_f=4.3, t_end=8.0, dt=0.01),
    Scenario(
        "paper_step",
        "the paper's example with r1 = step(t-1), total output loss at 2 (d_hat_broken was NaN here)",
        ["--r1", "step(t-1)", "--fault-time", "2", "--t-end", "3"],
        r1=lambda t: 0.0, steps1=[(1.0, 1.0)], r2=lambda t: np.sin(W * t), t_f=2.0, t_end=3.0),
    Scenario(
        "many_steps",
        "r1 a sum of 20 steps at irregular times (one at the fault, one at t_end), total output loss",
        ["--r1", steps_text(MANY), "--fault-time", "4", "--t-end", "10", "--dt", "0.01"],
        r1=lambda t: 0.0, steps1=MANY, r2=lambda t: np.sin(W * t), t_f=4.0, t_end=10.0, dt=0.01),
    Scenario(
        "q_degree_2",
        "q = 1/(0.05s+1)^2 (relative degree 2), a ramp and a step in r1, r2 = 0.5 cos 3t, total actuator loss",
        ["--q", "1/(0.05s+1)^2", "--g2", "(s+6)/((s+4)(s+5))", "--r1", "0.4t + step(t-1.5)", "--r2", "0.5*cos(3t)",
         "--fault-mode", "actuator-loss", "--fault-time", "3.05", "--t-end", "6", "--dt", "0.005"],
        r1=lambda t: 0.4 * t, steps1=[(1.5, 1.0)], r2=lambda t: 0.5 * np.cos(3 * t),
        q=(P(1), P([0.05, 1], [0.05, 1])), fault_mode="actuator-loss", t_f=3.05, t_end=6.0, dt=0.005),
    Scenario(
        "light_damping",
        "G1 = 1/(s^2+0.2s+1), half the output lost at 3.3337 (between samples), exponentials in r1 and r2",
        ["--g1", "1/(s^2+0.2s+1)", "--r1", "cos(1.3t+0.3) + 0.5*exp(-0.5t)", "--r2", "step(t) - exp(-2t)",
         "--severity", "0.5", "--fault-time", "3.3337", "--t-end", "10", "--dt", "0.01"],
        g1=(P(1), P([1, 0.2, 1])),
        r1=lambda t: np.cos(1.3 * t + 0.3) + 0.5 * np.exp(-0.5 * t),
        r2=lambda t: -np.exp(-2 * t), steps2=[(0.0, 1.0)],
        severity=0.5, t_f=3.3337, t_end=10.0, dt=0.01),
    Scenario(
        "mismatch_output",
        "plant 1 differs from the model, Q biproper, a step in r1 and in r2 at the fault, 40 % output loss between samples",
        ["--plant-g1", "(s+3)/((s+1.2)(s+2))", "--Q", "0.5(s+2)/(s+10)", "--r1", "sin(t) - 0.5*step(t-2.345)",
         "--r2", "0.2 + step(t-2.345)", "--severity", "0.4", "--fault-time", "2.345", "--t-end", "5", "--dt", "0.002"],
        plant_g1=(P([1, 3]), P([1, 1.2], [1, 2])), Q=(P(0.5, [1, 2]), P([1, 10])),
        r1=lambda t: np.sin(t), steps1=[(2.345, -0.5)], r2=lambda t: 0.2, steps2=[(2.345, 1.0)],
        severity=0.4, t_f=2.345, t_end=5.0, dt=0.002),
]
BY_NAME = {s.name: s for s in SCENARIOS}

# JSON trace -> (run, signal of the reference loop)
TRACES = {
    "y": ("fault", "y"), "d_hat": ("fault", "dh"), "u2": ("fault", "u2"), "g1u1": ("fault", "y1m"),
    "g2u2": ("fault", "y2"), "lost": ("fault", "lost"), "r1": ("fault", "r1"), "r2": ("fault", "r2"),
    "u1": ("fault", "u1"), "y_nominal": ("nominal", "y"), "d_hat_normal": ("nominal", "dh"),
    "y_uncompensated": ("uncompensated", "y"), "d_hat_broken": ("broken", "dh"),
}
SIGNALS = ["r1", "r2", "u1", "u2", "y", "dh", "y1m", "y2", "lost"]
OUTPUTS = {"r1": "r1_out", "r2": "r2_out"}


def loop(sc, faulted, compensate):
    """(A, B, C, D) of the loop in one mode, inputs (r1, r2), outputs SIGNALS.
    The blocks are the same in every mode (gains change, states do not), so the state
    layout is too and a state carries across the fault."""
    sev = sc.severity if faulted else 0.0
    actuator = 1 - sev if sc.fault_mode == "actuator-loss" else 1.0
    output = 1 - sev if sc.fault_mode == "output-loss" else 1.0

    def tf(nd, u, y, name):
        return ct.tf(nd[0], nd[1], inputs=u, outputs=y, name=name)

    def gain(k, u, y, name):
        return ct.tf([k], [1.0], inputs=u, outputs=y, name=name)

    g1p, g2p = sc.plant_g1 or sc.g1, sc.plant_g2 or sc.g2
    # eq. (35)'s compensator q/G2 of the model
    k = (np.polymul(sc.q[0], sc.g2[1]), np.polymul(sc.q[1], sc.g2[0]))
    blocks = [
        ct.summing_junction(inputs=["r1"], output="r1_out", name="s_r1"),  # the inputs as outputs
        ct.summing_junction(inputs=["r2"], output="r2_out", name="s_r2"),
        ct.summing_junction(inputs=["r1"], output="u1", name="s_u1"),
        gain(actuator, "u1", "u1a", "actuator"),
        tf(g1p, "u1a", "y1", "G1_plant"),
        tf(g1p, "u1", "y1s", "G1_unbroken"),  # what plant 1 would give without the fault
        gain(output, "y1", "y1o", "output"),
        tf(sc.g1, "u1", "y1m", "G1_model"),
        tf(g2p, "u2", "y2", "G2_plant"),
        tf(sc.g2, "u2", "y2m", "G2_model"),
        ct.summing_junction(inputs=["y1o", "y2"], output="y", name="s_y"),
        # eq. (1) with Theorem 3.1: d_hat = (1 + Q)(G1 u1 + G2 u2 - y)
        ct.summing_junction(inputs=["y1m", "y2m", "-y"], output="e", name="s_e"),
        tf(sc.Q, "e", "qe", "Q"),
        ct.summing_junction(inputs=["e", "qe"], output="dh", name="s_dh"),
        tf(k, "dh", "uc", "K"),
        gain(1.0 if compensate else 0.0, "uc", "ucg", "switch"),
        ct.summing_junction(inputs=["r2", "ucg"], output="u2", name="s_u2"),
        ct.summing_junction(inputs=["y1s", "-y1o"], output="lost", name="s_lost"),
    ]
    s = ct.interconnect(blocks, inputs=["r1", "r2"], outputs=[OUTPUTS.get(x, x) for x in SIGNALS])
    return tuple(np.asarray(m, float) for m in (s.A, s.B, s.C, s.D))


def grid(sc):
    n = int(round(sc.t_end / sc.dt)) + 1
    return np.arange(n) * sc.dt


def levels(sc, t):
    """The step parts of (r1, r2) at time t: right-continuous, 1 from t0 on."""
    return np.array([sum(a for t0, a in sc.steps1 if t >= t0), sum(a for t0, a in sc.steps2 if t >= t0)])


def run(sc, ts, faulted_after, compensate):
    """The SIGNALS at the times ts (rows), the plant broken for t > faulted_after."""
    modes = {f: loop(sc, f, compensate) for f in (False, True)}
    n = modes[False][0].shape[0]
    assert modes[True][0].shape[0] == n
    events = {t0 for t0, _ in sc.steps1 + sc.steps2} | {faulted_after}
    bounds = [0.0] + sorted(e for e in events if 0.0 < e < sc.t_end) + [sc.t_end]
    states = np.full((len(ts), n), np.nan)
    x = states[0] = np.zeros(n)
    for a, b in zip(bounds, bounds[1:]):
        # inside (a, b) the mode and the step levels are those just after a
        A, B, _, _ = modes[a >= faulted_after]
        lev = levels(sc, a)

        def f(t, z):
            return A @ z + B @ (np.array([sc.r1(t), sc.r2(t)]) + lev)

        # From sample to sample, each an endpoint of the integration: DOP853's dense output
        # between its steps is only of order 7 and was off by up to 2e-9 on a lightly damped loop.
        # The samples in (a, b] (the one at t = 0 is the zero state), then b itself.
        t = a
        for k in [*np.flatnonzero((ts > a) & (ts <= b)), None]:
            tb = b if k is None else ts[k]
            if tb > t:
                sol = solve_ivp(f, (t, tb), x, method="DOP853", rtol=RTOL, atol=ATOL)
                assert sol.success, sol.message
                x, t = sol.y[:, -1], tb
            if k is not None:
                states[k] = x
    out = np.empty((len(ts), len(SIGNALS)))
    for i, t in enumerate(ts):
        _, _, C, D = modes[t > faulted_after]
        out[i] = C @ states[i] + D @ (np.array([sc.r1(t), sc.r2(t)]) + levels(sc, t))
    return {name: out[:, j] for j, name in enumerate(SIGNALS)}


def reference(sc):
    ts = grid(sc)
    runs = {
        "fault": run(sc, ts, sc.t_f, True),
        "nominal": run(sc, ts, np.inf, True),
        "uncompensated": run(sc, ts, sc.t_f, False),
        "broken": run(sc, ts, -np.inf, True),
    }
    return ts, {trace: runs[r][sig] for trace, (r, sig) in TRACES.items()}


def simulate(sc, ftc):
    out = subprocess.run([ftc, "simulate", "--format", "json", *sc.flags], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"ftc simulate exited {out.returncode}: {out.stderr.strip()}")
    return json.loads(out.stdout)


def compare(sc, ftc):
    """{trace: (max error, bound)} of one scenario; 't' checks the sample grid exactly."""
    got = simulate(sc, ftc)
    ts, want = reference(sc)
    result = {}
    t = np.asarray(got["t"], float)
    result["t"] = (float(np.max(np.abs(t - ts))) if t.shape == ts.shape else np.inf, 0.0)
    for trace, ref in want.items():
        g = np.asarray(got.get(trace, []), float)
        if g.shape != ref.shape or not np.all(np.isfinite(g)):
            result[trace] = (np.inf, 0.0)  # missing, wrong length, NaN or infinite
            continue
        result[trace] = (float(np.max(np.abs(g - ref))), BOUND * max(1.0, float(np.max(np.abs(ref)))))
    return result


def failures(result):
    return [k for k, (err, bound) in result.items() if not err <= bound]


def line(sc, result, seconds=None):
    cells = " ".join(f"{k} {err:.1e}" for k, (err, _) in result.items() if k != "t")
    took = f" ({seconds:.1f} s)" if seconds is not None else ""
    return f"{sc.name}{took}: {cells}"


def ftc_path(arg=None):
    return arg or os.environ.get("FTC") or os.path.join(ROOT, "target", "release", "ftc")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ftc", help="the ftc binary (default: $FTC, else target/release/ftc)")
    ap.add_argument("scenarios", nargs="*", help=f"some of: {' '.join(BY_NAME)} (default: all)")
    args = ap.parse_args()
    ok = bad = 0
    print(f"max |ftc - python-control + solve_ivp (DOP853, rtol {RTOL:g})| per trace, bound {BOUND:g} x max(1, max |trace|)")
    for name in args.scenarios or list(BY_NAME):
        sc = BY_NAME[name]
        t0 = time.perf_counter()
        result = compare(sc, ftc_path(args.ftc))
        print(line(sc, result, time.perf_counter() - t0))
        wrong = failures(result)
        if wrong:
            print(f"  FAILED {sc.name}: {', '.join(wrong)} above the bound")
        ok, bad = ok + (not wrong), bad + bool(wrong)
    print(f"{ok} passed, {bad} failed")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()

"""An independent reference for a scenario far from the paper's example.

The loop is built again from its blocks with python-control's interconnect and
integrated with scipy's solve_ivp (DOP853, rtol 1e-12) piece by piece across the
reference step and the fault, inputs evaluated exactly. Both plants differ from the
model, Q != 0, the references are a step plus sinusoids, and 70 % of u1 is lost at
t = 4.3 s, between samples. Run by `bash .ci/x bench` in the peers' virtual env:

    python crosscheck.py FTC_JSON      (FTC_JSON from the ftc command below)

ftc simulate --format json --plant-g1 "1.3(s+3)/((s+1)(s+2.5))" --plant-g2 "1.1(s+6)/((s+4)(s+5))"
  --q "1/(0.05s+1)" --Q "0.5/(s+10)" --r1 "step(t-1) + 0.3*sin(2t)" --r2 "0.5*cos(t)"
  --fault-mode actuator-loss --severity 0.7 --fault-time 4.3 --t-end 8 --dt 0.01
"""
import json
import sys
import warnings

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

warnings.simplefilter("ignore")
ftc = json.load(open(sys.argv[1]))
G1m, G2m = ct.tf([1, 3], [1, 3, 2]), ct.tf([1, 6], [1, 9, 20])
G1p, G2p = ct.tf([1.3, 3.9], [1, 3.5, 2.5]), ct.tf([1.1, 6.6], [1, 9, 20])
q, Q = ct.tf([1], [0.05, 1]), ct.tf([0.5], [1, 10])
K = ct.minreal(q / G2m, verbose=False)
SEVERITY, T_FAULT, T_STEP, DT = 0.7, 4.3, 1.0, 0.01


def loop(faulted):
    a = 1 - SEVERITY if faulted else 1.0
    blocks = [
        ct.tf2io(ct.tf([a], [1]), inputs="u1", outputs="u1a", name="actuator"),
        ct.tf2io(G1p, inputs="u1a", outputs="y1", name="G1p"),
        ct.tf2io(G1m, inputs="u1", outputs="y1m", name="G1m"),
        ct.tf2io(G2p, inputs="u2", outputs="y2", name="G2p"),
        ct.tf2io(G2m, inputs="u2", outputs="y2m", name="G2m"),
        ct.tf2io(Q, inputs="e", outputs="qe", name="Q"),
        ct.tf2io(K, inputs="dh", outputs="uc", name="K"),
        ct.summing_junction(inputs=["r1"], output="u1", name="s_u1"),
        ct.summing_junction(inputs=["y1", "y2"], output="y", name="s_y"),
        ct.summing_junction(inputs=["y1m", "y2m", "-y"], output="e", name="s_e"),
        ct.summing_junction(inputs=["e", "qe"], output="dh", name="s_d"),
        ct.summing_junction(inputs=["r2", "uc"], output="u2", name="s_u2"),
    ]
    s = ct.interconnect(blocks, inputs=["r1", "r2"], outputs=["y", "dh", "u2"])
    return [np.asarray(m) for m in (s.A, s.B, s.C, s.D)]


def r(t):
    return np.array([float(t >= T_STEP) + 0.3 * np.sin(2 * t), 0.5 * np.cos(t)])


def advance(sys_, x, ta, tb):
    if tb <= ta:
        return x
    A, B = sys_[0], sys_[1]
    sol = solve_ivp(lambda t, z: A @ z + B @ r(t), (ta, tb), x, rtol=1e-12, atol=1e-14, method="DOP853")
    return sol.y[:, -1]


healthy, faulted = loop(False), loop(True)
x_step = advance(healthy, np.zeros(healthy[0].shape[0]), 0.0, T_STEP)
x_fault = advance(healthy, x_step, T_STEP, T_FAULT)
worst = 0.0
for t in [0.5, 1.0, 2.0, 4.3, 4.31, 5.0, 6.5, 8.0]:
    if t <= T_STEP:
        sys_, x = healthy, advance(healthy, np.zeros(healthy[0].shape[0]), 0.0, t)
    elif t <= T_FAULT:
        sys_, x = healthy, advance(healthy, x_step, T_STEP, t)
    else:
        sys_, x = faulted, advance(faulted, x_fault, T_FAULT, t)
    want = sys_[2] @ x + sys_[3] @ r(t)
    k = int(round(t / DT))
    got = np.array([ftc["y"][k], ftc["d_hat"][k], ftc["u2"][k]])
    worst = max(worst, float(np.max(np.abs(got - want))))
print(f"cross-check (mismatch, Q != 0, actuator loss, step + sines): max |ftc - solve_ivp| over y, d_hat, u2 = {worst:.1e}")
sys.exit(0 if worst < 1e-9 else 1)

"""The paper's example against its closed form at 30 digits (issue 22, item 16).

Every signal of the example is a finite sum of c·exp(λ(t − t0)) switched on at t0:
a proper H with simple poles p_i driven from rest by exp(λτ) gives
H(λ)exp(λτ) + Σ_i Res_i(H) exp(p_i τ)/(p_i − λ). With model = plant (FIGURE1.md):
y = G1u1 + G2r2 up to t_f, and y = G2r2 + q·d̂ after it, with d̂ = G1u1 for t > t_f.
mpmath evaluates these at the exact grid k/1000; `ftc simulate` must agree at every
one of the 20,001 samples to 1e-12 of the peak (it measures about 1e-13: the state is
re-anchored every 256 samples, so rounding does not grow along the run).
"""
import json
import subprocess

import mpmath as mp

import crosscheck as cc

mp.mp.dps = 30
W = 4 * mp.pi / 10
J = mp.mpc(0, 1)
TF = mp.mpf(10)


def xfer(k, zeros, poles):
    """(H(s), [(p_i, Res_i)]) of H = k Π(s − z)/Π(s − p), simple poles."""
    k, zeros, poles = mp.mpf(k), [mp.mpf(z) for z in zeros], [mp.mpf(p) for p in poles]

    def h(s):
        v = k
        for z in zeros:
            v *= s - z
        for p in poles:
            v /= s - p
        return v

    res = []
    for i, p in enumerate(poles):
        v = k
        for z in zeros:
            v *= p - z
        for j, q in enumerate(poles):
            if j != i:
                v /= p - q
        res.append((p, v))
    return h, res


def through(h_res, sig):
    h, res = h_res
    out = []
    for t0, lam, c in sig:
        out.append((t0, lam, c * h(lam)))
        out.extend((t0, p, c * r / (p - lam)) for p, r in res)
    return out


def at(sig, t):
    return sum((c * mp.exp(lam * (t - t0)) for t0, lam, c in sig if t > t0), mp.mpc(0)).real


def test_the_paper_example_is_its_closed_form_to_1e_12_of_the_peak():
    g1, g2, q = xfer(1, [-3], [-1, -2]), xfer(1, [-6], [-4, -5]), xfer(100, [], [-100])
    sine = [(mp.mpf(0), J * W, 1 / (2 * J)), (mp.mpf(0), -J * W, -1 / (2 * J))]
    g1u1, g2r2 = through(g1, sine), through(g2, sine)
    # d̂ = G1u1 from t_f on, as terms switched on at t_f.
    d_hat = [(TF, lam, c * mp.exp(lam * (TF - t0))) for t0, lam, c in g1u1]
    q_d = through(q, d_hat)
    out = subprocess.run([cc.ftc_path(), "simulate", "--format", "json"], capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert len(got["t"]) == 20001
    worst = {"y": 0.0, "d_hat": 0.0}
    peak = {"y": 0.0, "d_hat": 0.0}
    for k in range(0, 20001):
        t = mp.mpf(k) / 1000
        y = at(g2r2, t) + (at(q_d, t) if t > TF else at(g1u1, t))
        d = at(g1u1, t) if t > TF else mp.mpf(0)
        for name, want in (("y", y), ("d_hat", d)):
            worst[name] = max(worst[name], abs(float(got[name][k]) - float(want)))
            peak[name] = max(peak[name], abs(float(want)))
    print(f"against 30 digits: y {worst['y']:.2e}, d_hat {worst['d_hat']:.2e} (peaks {peak['y']:.3f}, {peak['d_hat']:.3f})")
    for name in worst:
        assert worst[name] <= 1e-12 * peak[name], f"{name} off by {worst[name]:.2e} of a peak {peak[name]:.3f}"

"""The sweep benchmark's peer: the same points run by a python-control loop.

The paper's example (0-20 s, dt 1 ms, the fault at 10 s) over plant-gain
mismatch k (the real G1 = k G1) x q's time constant tau. For each point the
loop is built with python-control's `interconnect` (plant normal and plant
broken), simulated with `forced_response` before and after the fault, and
max |y - y_nominal| after the fault and max |u2| are read off: what a user
writes without this project. The peer runs on a spread subset of the points
(its cost per point does not depend on which); `ftc sweep` runs all of them,
in the same run, and both figures are printed per point.

    python sweep_peer.py --ftc BIN [--peer-points 12] [--reps 3]
"""
import argparse
import os
import statistics
import subprocess
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import control as ct  # noqa: E402
import numpy as np  # noqa: E402

K = np.linspace(0.5, 1.5, 41)
TAU = np.geomspace(1e-3, 1e-1, 25)
DT, T_END, T_F = 1e-3, 20.0, 10.0
W = 0.4 * np.pi


def loop(k, tau, faulted):
    g1 = ([1.0, 3.0], [1.0, 3.0, 2.0])
    g2 = ([1.0, 6.0], [1.0, 9.0, 20.0])
    comp = (np.polymul([1.0], g2[1]), np.polymul([tau, 1.0], g2[0]))  # q/G2
    blocks = [
        ct.tf(np.multiply(k, g1[0]), g1[1], inputs="u1", outputs="y1p", name="G1p"),
        ct.tf(*g1, inputs="u1", outputs="y1m", name="G1m"),
        ct.tf(*g2, inputs="u2", outputs="y2p", name="G2p"),
        ct.tf(*g2, inputs="u2", outputs="y2m", name="G2m"),
        ct.tf(*comp, inputs="d_hat", outputs="uc", name="K"),
        ct.tf([0.0 if faulted else 1.0], [1.0], inputs="y1p", outputs="y1f", name="fault"),
        ct.summing_junction(inputs=["r1"], output="u1", name="s_u1"),
        ct.summing_junction(inputs=["y1f", "y2p"], output="y", name="s_y"),
        ct.summing_junction(inputs=["y1m", "y2m", "-y"], output="d_hat", name="s_d"),
        ct.summing_junction(inputs=["r2", "uc"], output="u2", name="s_u2"),
    ]
    return ct.interconnect(blocks, inputs=["r1", "r2"], outputs=["y", "u2"])


def peer_point(k, tau):
    t = np.arange(int(round(T_END / DT)) + 1) * DT
    u = np.vstack([np.sin(W * t), np.sin(W * t)])
    healthy, broken = loop(k, tau, False), loop(k, tau, True)
    nominal = ct.forced_response(healthy, t, u, return_x=True)
    kf = int(round(T_F / DT))
    after = ct.forced_response(broken, t[kf:] - t[kf], u[:, kf:], X0=nominal.states[:, kf])
    y_nom, y = nominal.outputs[0], np.concatenate([nominal.outputs[0][:kf], after.outputs[0]])
    u2 = np.concatenate([nominal.outputs[1][:kf], after.outputs[1]])
    return np.max(np.abs(y[kf + 1:] - y_nom[kf + 1:])), np.max(np.abs(u2))


def ftc_sweep(ftc, threads=None):
    cmd = [ftc, "sweep", "--param", "k=1", "--param", "tau=0.01", "--plant-g1", "k*(s+3)/((s+1)(s+2))",
           "--q", "1/(tau*s+1)", "--over", "k=0.5:1.5:41", "--over", "tau=1e-3:1e-1:25:log",
           "--metrics", "max_error,peak_u2,steady_error,max_error_sampled"]
    if threads:
        cmd += ["--threads", str(threads)]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - t0, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ftc", default="./target/release/ftc")
    ap.add_argument("--peer-points", type=int, default=12)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--monte-carlo", action="store_true", help="also time 1,000 seeds with noise and detection")
    a = ap.parse_args()
    points = [(k, tau) for k in K for tau in TAU]
    pick = np.linspace(0, len(points) - 1, a.peer_points).round().astype(int)
    ours, peer = [], []
    rows = None
    for _ in range(a.reps):  # interleaved: a round of ours, then a round of the peer's points
        secs, text = ftc_sweep(a.ftc)
        ours.append(secs / len(points))
        rows = [r.split(",") for r in text.strip().split("\n")[1:]]
        t0 = time.perf_counter()
        worst = 0.0
        for i in pick:
            k, tau = points[i]
            me, pu = peer_point(k, tau)
            worst = max(worst, abs(me - float(rows[i][5])) / max(me, 1e-12))  # the peer reads its samples
        peer.append((time.perf_counter() - t0) / len(pick))
    o, p = statistics.median(ours), statistics.median(peer)
    print(f"sweep 41 x 25 (k x tau), paper's example 0-20 s dt 1 ms, {len(points)} points, 2 cores:")
    print(f"  ftc sweep:               {o * 1e3:8.3f} ms/point  = {1 / o:8.0f} points/s (median of {a.reps}, whole grid, wall time)")
    print(f"  python-control loop:     {p * 1e3:8.3f} ms/point  = {1 / p:8.1f} points/s (interconnect + forced_response, {len(pick)} points a round)")
    print(f"  ratio:                   {p / o:8.0f}x   (goals: >= 4000 points/s, >= 300x)")
    print(f"  max_error agreement at the peer's points: {worst:.1e} relative (forced_response interpolates the inputs linearly)")
    if a.monte_carlo:
        cmd = [a.ftc, "sweep", "--noise-rms", "0.01", "--detect-threshold", "0.05", "--detect-dwell", "0.01",
               "--over", "noise_seed=1:1000", "--summarise", "noise_seed", "--metrics", "max_error"]
        times = []
        for _ in range(a.reps):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        m = statistics.median(times)
        print(f"Monte Carlo, 1000 seeds with noise (dt 1 ms) and detection, paper's example 0-20 s, 2 cores:")
        print(f"  ftc sweep --summarise:   {m / 1000 * 1e3:8.3f} ms/point  = {1000 / m:8.0f} points/s (median of {a.reps}; goal >= 2000)")


if __name__ == "__main__":
    main()

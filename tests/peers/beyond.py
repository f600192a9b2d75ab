"""An independent reference for the loop beyond the ideal (issue 11): fault kinds
(stuck, bias, drift), repair, the actuator limit (estimator reading the applied or the
commanded u2) and the conditional trigger, against `ftc simulate --format json`.

The loop is built again with python-control's `interconnect` from polynomials written
here. Unlike the crate, which carries a held output, an offset or the saturated u2 as
states of one autonomous system, this reference feeds them as inputs: the held value, the
offset V or V (t - t_f), and the saturated level +-U. scipy's solve_ivp (DOP853, rtol
1e-12) integrates from sample to sample; saturation entry and exit and the trigger are
solve_ivp events (terminal, with a direction), located by its root finder and then
refined by brentq on the dense output to 1e-14 s, and the integration restarts in the
new mode there. Every compared trace must agree at every sample within crosscheck.BOUND.
"""
import numpy as np
import control as ct
from dataclasses import dataclass, field
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import crosscheck as cc

import os
DEBUG = os.environ.get("DEBUG")
SIGNALS = ["y", "dh", "u2", "u2a", "y2", "lost"]


@dataclass
class Case:
    name: str
    about: str
    flags: list
    kind: str = "output-loss"  # output-loss | stuck | bias | drift
    value: float = 0.0
    t_f: float = 10.0
    repair: float = None
    limit: float = None
    commanded: bool = False
    when: tuple = None  # (signal, above, level)
    detect: tuple = None  # (threshold H, dwell D)
    on_detection: bool = False
    flags_extra: list = field(default_factory=list)
    plant_g1: tuple = None
    t_end: float = 20.0
    dt: float = 0.001
    g1: tuple = cc.PAPER_G1
    g2: tuple = cc.PAPER_G2
    q: tuple = cc.PAPER_Q
    traces: list = field(default_factory=lambda: [
        "y", "d_hat", "u2", "u2_applied", "g2u2", "lost", "y_nominal", "d_hat_normal",
        "y_uncompensated", "d_hat_broken"])


CASES = [
    Case("bias_repaired", "a bias of 0.8 from 7.3456 s, repaired at 12.5 s",
         ["--fault-mode", "bias", "--fault-value", "0.8", "--fault-time", "7.3456", "--repair-time", "12.5"],
         kind="bias", value=0.8, t_f=7.3456, repair=12.5),
    Case("drift", "a drift of -0.35 per second from 6.0005 s",
         ["--fault-mode", "drift", "--fault-value", "-0.35", "--fault-time", "6.0005", "--t-end", "12"],
         kind="drift", value=-0.35, t_f=6.0005, t_end=12.0),
    Case("stuck_repaired", "plant 1's output stuck from 4.1234 s, repaired at 9.87 s",
         ["--fault-mode", "stuck", "--fault-time", "4.1234", "--repair-time", "9.87", "--t-end", "14"],
         kind="stuck", t_f=4.1234, repair=9.87, t_end=14.0),
    Case("saturated_applied", "|u2| <= 8, the estimator reading the applied u2, output loss at 10.0003 s",
         ["--u2-limit", "8", "--fault-time", "10.0003"], limit=8.0, t_f=10.0003),
    Case("saturated_commanded", "|u2| <= 8, the estimator reading the commanded u2",
         ["--u2-limit", "8", "--estimator-input", "commanded", "--fault-time", "10.0003"],
         limit=8.0, commanded=True, t_f=10.0003),
    Case("triggered", "the fault when y > 0.9 (about 1.196 s), repaired at 6 s, t_end 8",
         ["--fault-when", "y > 0.9", "--repair-time", "6", "--t-end", "8"],
         when=("y", True, 0.9), repair=6.0, t_end=8.0),
    Case("detect_always", "a detector |d_hat| > 0.1 for 0.05 s, compensating always, plant 1 off the model (false alarms)",
         ["--detect-threshold", "0.1", "--detect-dwell", "0.05", "--plant-g1", "1.2(s+3)/((s+1)(s+2))", "--t-end", "14"],
         detect=(0.1, 0.05), plant_g1=(cc.P(1.2, [1, 3]), cc.P([1, 1], [1, 2])), t_end=14.0,
         traces=["y", "d_hat", "u2", "g2u2", "lost"]),
    Case("detect_on_detection", "the same detector switching the compensator on at its first declaration",
         ["--detect-threshold", "0.1", "--detect-dwell", "0.05", "--compensate", "on-detection", "--fault-time", "9.9999",
          "--t-end", "14"],
         detect=(0.1, 0.05), on_detection=True, t_f=9.9999, t_end=14.0,
         traces=["y", "d_hat", "u2", "g2u2", "lost"]),
]
BY_NAME = {c.name: c for c in CASES}


def loop(c, faulted, compensate, sat):
    """(A, B, C, D) of one mode; inputs (r1, r2, usat, off), outputs SIGNALS.
    usat is the saturated u2 (+-U, used when sat != 0); off is what the fault puts in
    place of, or adds to, plant 1's output (the held value, the offset)."""
    def tf(nd, u, y, name):
        return ct.tf(nd[0], nd[1], inputs=u, outputs=y, name=name)

    def gain(k, u, y, name):
        return ct.tf([k], [1.0], inputs=u, outputs=y, name=name)

    k = (np.polymul(c.q[0], c.g2[1]), np.polymul(c.q[1], c.g2[0]))
    lin = 1.0 if sat == 0 else 0.0
    keep = 1.0  # how much of plant 1's output arrives
    if faulted:
        keep = 0.0 if c.kind in ("output-loss", "stuck") else 1.0
    add = 1.0 if faulted and c.kind in ("stuck", "bias", "drift") else 0.0
    blocks = [
        ct.summing_junction(inputs=["r1"], output="u1", name="s_u1"),
        tf(c.plant_g1 or c.g1, "u1", "y1", "G1"),
        tf(c.g1, "u1", "y1m", "G1_model"),
        gain(keep, "y1", "y1k", "keep"),
        gain(add, "off", "offk", "add"),
        ct.summing_junction(inputs=["y1k", "offk"], output="y1o", name="s_arrive"),
        gain(lin, "u2", "u2l", "linear"),
        ct.summing_junction(inputs=["u2l", "usat"], output="u2a", name="s_applied"),
        tf(c.g2, "u2a", "y2", "G2_plant"),
        tf(c.g2, "u2" if c.commanded else "u2a", "y2m", "G2_model"),
        ct.summing_junction(inputs=["y1o", "y2"], output="y", name="s_y"),
        ct.summing_junction(inputs=["y1m", "y2m", "-y"], output="dh", name="s_e"),
        tf(k, "dh", "uc", "K"),
        gain(1.0 if compensate else 0.0, "uc", "ucg", "switch"),
        ct.summing_junction(inputs=["r2", "ucg"], output="u2", name="s_u2"),
        ct.summing_junction(inputs=["y1", "-y1o"], output="lost", name="s_lost"),
    ]
    s = ct.interconnect(blocks, inputs=["r1", "r2", "usat", "off"], outputs=SIGNALS)
    return tuple(np.asarray(m, float) for m in (s.A, s.B, s.C, s.D))


def r(t):
    return np.array([np.sin(cc.W * t), np.sin(cc.W * t)])


def run(c, ts, fault, compensate, repair, detecting=False):
    """The SIGNALS at ts; fault: a time, None (never), -inf (from the start) or 'when'."""
    modes = {}

    def mode(f, sat):
        key = (f, sat, st["comp"])
        if key not in modes:
            modes[key] = loop(c, f, st["comp"], sat)
        return modes[key]

    detect = c.detect if detecting else None
    st = {"f": fault == -np.inf, "sat": 0, "tf": 0.0 if fault == -np.inf else None,
          "hold": 0.0, "repaired": False, "above": None, "declared": [],
          "comp": bool(compensate) and not (detect and c.on_detection)}
    n = mode(False, 0)[0].shape[0]

    def declare(t):
        st["above"] = (st["above"][0], st["above"][1], True)
        st["declared"].append(t)
        if c.on_detection:
            st["comp"] = True

    def rise(t, side):
        st["above"] = (t, side, False)
        if detect[1] <= 0:
            declare(t)

    def inputs(t):
        usat = st["sat"] * c.limit if st["sat"] else 0.0
        off = 0.0
        if st["f"]:
            if c.kind == "stuck":
                off = st["hold"]
            elif c.kind == "bias":
                off = c.value
            elif c.kind == "drift":
                off = c.value * (t - st["tf"])
        return np.concatenate([r(t), [usat, off]])

    def out(t, z):
        _, _, C, D = mode(st["f"], st["sat"])
        return C @ z + D @ inputs(t)

    def sig(t, z, name):
        return out(t, z)[SIGNALS.index(name)]

    def settle(t, z):
        """The mode at the right limit after a discrete change."""
        for _ in range(4):
            changed = False
            if detect:
                v = sig(t, z, "dh")
                if st["above"] is None and abs(v) > detect[0]:
                    rise(t, 1 if v > 0 else -1)
                    changed = True
                elif st["above"] is not None and abs(v) <= detect[0]:
                    st["above"] = None
                    changed = True
                elif st["above"] is not None and st["above"][1] * v < 0:
                    # a jump across zero, still beyond the threshold: the same episode
                    since, side, declared = st["above"]
                    st["above"] = (since, -side, declared)
                    changed = True
            if fault == "when" and st["tf"] is None:
                name, above, level = c.when
                v = sig(t, z, name)
                if (above and v > level) or (not above and v < level):
                    start_fault(t, z)
                    changed = True
            if c.limit is not None:
                v = sig(t, z, "u2")
                u, s = c.limit, st["sat"]
                want = 1 if s == 0 and v > u else -1 if s == 0 and v < -u else 0 if (s == 1 and v < u) or (s == -1 and v > -u) else s
                if want != s:
                    if DEBUG:
                        print("settle", s, "->", want, t, v)
                    st["sat"] = want
                    changed = True
            if not changed:
                return

    def start_fault(t, z):
        if c.kind == "stuck":
            st["hold"] = sig(t, z, "y") - sig(t, z, "y2")  # plant 1's output as it arrives, healthy
        st["f"], st["tf"] = True, t

    def guards():
        """(event function of (t, z), what happens) for the current mode."""
        g = []
        if c.limit is not None:
            u = c.limit
            if st["sat"] == 0:
                g.append((lambda t, z: sig(t, z, "u2") - u, ("sat", 1)))
                g.append((lambda t, z: -u - sig(t, z, "u2"), ("sat", -1)))
            elif st["sat"] == 1:
                g.append((lambda t, z: u - sig(t, z, "u2"), ("sat", 0)))
            else:
                g.append((lambda t, z: sig(t, z, "u2") + u, ("sat", 0)))
        if detect:
            h = detect[0]
            if st["above"] is None:
                g.append((lambda t, z: sig(t, z, "dh") - h, ("above", 1)))
                g.append((lambda t, z: -h - sig(t, z, "dh"), ("above", -1)))
            else:
                side = st["above"][1]
                g.append((lambda t, z: h - side * sig(t, z, "dh"), ("below", None)))
        if fault == "when" and st["tf"] is None:
            name, above, level = c.when
            g.append((lambda t, z: (1 if above else -1) * (sig(t, z, name) - level), ("fault", None)))
        return g

    scheduled = []
    if isinstance(fault, float) and np.isfinite(fault):
        scheduled.append(("fault", fault))
    done_set = set()

    def done(s):
        if s[0] == "dwell":
            return False
        if s[0] == "repair":
            return st["repaired"] or not st["f"] or s[1] <= st["tf"]
        return s[0] in done_set

    def act(s, t, z):
        if s[0] == "dwell":
            declare(t)
            return
        if s[0] == "fault":
            start_fault(t, z)
            done_set.add("fault")
        else:
            st["f"], st["repaired"] = False, True

    if repair is not None:
        scheduled.append(("repair", repair))

    states = np.empty((len(ts), n))
    record = np.empty((len(ts), len(SIGNALS)))
    z, t = np.zeros(n), 0.0
    settle(t, z)
    for k, tk in enumerate(ts):
        if k > 0:
            while t < tk:
                dwell = [("dwell", st["above"][0] + detect[1])] if detect and st["above"] and not st["above"][2] else []
                nexts = [s for s in scheduled + dwell if t < s[1] < tk and not done(s)]
                stop = min([s[1] for s in nexts], default=tk)
                A, B, _, _ = mode(st["f"], st["sat"])
                gs = guards()
                evs = []
                for fn, _ in gs:
                    ev = (lambda fn: (lambda tt, zz: fn(tt, zz)))(fn)
                    ev.terminal, ev.direction = True, 1
                    evs.append(ev)
                sol = solve_ivp(lambda tt, zz: A @ zz + B @ inputs(tt), (t, stop), z, method="DOP853",
                                rtol=cc.RTOL, atol=cc.ATOL, events=evs or None, dense_output=True)
                assert sol.success, sol.message
                hit = [(sol.t_events[i][0], i) for i in range(len(evs)) if len(sol.t_events[i])]
                # A crossing at the very start is the switch just taken, seen again.
                hit = [(te, i) for te, i in hit if te > t + 1e-10]
                if hit:
                    te, i = min(hit)
                    fn = gs[i][0]
                    lo = max(t, te - 1e-6)
                    if fn(lo, sol.sol(lo)) <= 0 < fn(te + 1e-9, sol.sol(min(te + 1e-9, stop))):
                        te = brentq(lambda s: fn(s, sol.sol(s)), lo, min(te + 1e-9, stop), xtol=1e-14)
                    # To the side where the switch holds, as the crate does.
                    for _ in range(1000):
                        if fn(te, sol.sol(te)) > 0:
                            break
                        te = np.nextafter(te, np.inf)
                    z, t = sol.sol(te), te
                    what, arg = gs[i][1]
                    if DEBUG:
                        print("event", what, arg, te, "from sat", st["sat"], "u2", sig(te, z, "u2"))
                    if what == "sat":
                        st["sat"] = arg
                    elif what == "above":
                        rise(t, arg)
                    elif what == "below":
                        st["above"] = None
                    else:
                        start_fault(t, z)
                    settle(t, z)
                    continue
                z, t = sol.y[:, -1], stop
                for s in nexts:
                    if s[1] == stop:
                        act(s, t, z)
                settle(t, z)
        record[k] = out(tk, z)
        dwell = [("dwell", st["above"][0] + detect[1])] if detect and st["above"] and not st["above"][2] else []
        for s in scheduled + dwell:
            if s[1] == tk and not done(s):
                act(s, tk, z)
                settle(tk, z)
    return {name: record[:, j] for j, name in enumerate(SIGNALS)}, st



def reference(c, ts):
    fault = "when" if c.when else float(c.t_f)
    fault_run, st = run(c, ts, fault, True, c.repair, detecting=True)
    tf = st["tf"]
    fixed = float(tf) if tf is not None else None
    nominal, _ = run(c, ts, None, True, None)
    unc, _ = run(c, ts, fixed, False, c.repair)
    broken, _ = run(c, ts, -np.inf, True, None)
    return {
        "y": fault_run["y"], "d_hat": fault_run["dh"], "u2": fault_run["u2"], "u2_applied": fault_run["u2a"],
        "g2u2": fault_run["y2"], "lost": fault_run["lost"], "y_nominal": nominal["y"],
        "d_hat_normal": nominal["dh"], "y_uncompensated": unc["y"], "d_hat_broken": broken["dh"],
    }, tf, st["declared"]


def compare(c, ftc):
    got = cc.simulate(c, ftc)
    ts = np.arange(int(round(c.t_end / c.dt)) + 1) * c.dt
    want, tf, declared = reference(c, ts)
    result = {}
    for trace in c.traces:
        g = np.asarray(got.get(trace, []), float)
        ref = want[trace]
        if g.shape != ref.shape or not np.all(np.isfinite(g)):
            result[trace] = (np.inf, 0.0)
            continue
        result[trace] = (float(np.max(np.abs(g - ref))), cc.BOUND * max(1.0, float(np.max(np.abs(ref)))))
    if c.when or c.detect:
        import json, subprocess
        rep = subprocess.run([ftc, "report", *c.flags], capture_output=True, text=True, check=True)
        metrics = json.loads(rep.stdout)["metrics"]
        if c.when:
            found = metrics.get("triggered_fault_time")
            result["trigger_time"] = (abs(found - tf) if found is not None and tf is not None else np.inf, 1e-12 * max(1.0, tf or 1.0))
        if c.detect:
            got_d = (metrics.get("detection") or {}).get("declarations", [])
            err = max((abs(a - b) for a, b in zip(got_d, declared)), default=0.0) if len(got_d) == len(declared) else np.inf
            result["declarations"] = (err, 1e-12 * c.t_end)
    return result


if __name__ == "__main__":
    import sys
    ftc = cc.ftc_path(None)
    bad = 0
    for c in CASES if len(sys.argv) < 2 else [BY_NAME[n] for n in sys.argv[1:]]:
        res = compare(c, ftc)
        print(c.name, " ".join(f"{k} {e:.1e}" for k, (e, _) in res.items()))
        wrong = cc.failures(res)
        if wrong:
            print("  FAILED", wrong)
            bad += 1
    sys.exit(1 if bad else 0)

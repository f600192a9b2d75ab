"""The exported scripts (`ftc export --format python|matlab`, issue 9): the python-control
script is run in this venv for the paper's example and for one with mismatch, Q != 0 and a
step reference, and its y, d_hat and u2 are compared with `ftc simulate` at every sample
(python-control's forced_response interpolates the input linearly between samples, so the
bound is 1e-6 relative to the trace). There is no MATLAB here: the MATLAB script is checked
by a small parser of the subset it uses (statements, balanced brackets, closed strings,
only functions it defines or the Control System Toolbox and MATLAB provide)."""
import csv
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import crosscheck as cc

CASES = {
    "paper": [],
    "mismatch_Q_step": ["--plant-g1", "1.3(s+3)/((s+1)(s+2.5))", "--plant-g2", "1.1(s+6)/((s+4)(s+5))",
                        "--Q", "0.5/(s+10)", "--r1", "step(t-1) + 0.3*sin(2t)", "--r2", "0.5*cos(t)",
                        "--fault-mode", "actuator-loss", "--severity", "0.7", "--fault-time", "4.3",
                        "--t-end", "8", "--dt", "0.002"],
    # Found by review: events between samples (and a step at the fault) broke
    # forced_response's even spacing; a biproper G2 made an algebraic loop.
    "events_off_grid": ["--r1", "sin(0.4*pi*t) + 0.5*step(t-1.2345)", "--r2", "sin(0.4*pi*t) + step(t-3.0005)",
                        "--fault-time", "3.0005", "--t-end", "6"],
    "biproper_g2": ["--g2", "(s+6)/(s+4)", "--q", "(0.5s+1)/(0.01s+1)", "--t-end", "6", "--fault-time", "3"],
    # Every fault mode and a repair (issue 22, item 14): the fault's own signal
    # on y, a stuck output's level read at the fault, the mode back at t_r.
    "stuck_repair": ["--fault-mode", "stuck", "--fault-time", "3.0005", "--repair-time", "5.4321", "--t-end", "8"],
    "stuck_biproper_g1": ["--g1", "2(s+3)/(s+1)", "--fault-mode", "stuck", "--fault-time", "2.5", "--t-end", "5",
                          "--r1", "step(t-1) + sin(t)"],
    "bias": ["--fault-mode", "bias", "--fault-value", "0.4", "--fault-time", "3.0005", "--t-end", "8"],
    "drift_mismatch_repair": ["--fault-mode", "drift", "--fault-value", "-0.3", "--plant-g2", "1.1(s+6)/((s+4)(s+5))",
                              "--Q", "0.5/(s+10)", "--fault-time", "2", "--repair-time", "6.5", "--t-end", "9"],
    "loss_repair": ["--repair-time", "12", "--severity", "0.6"],
}


def export(fmt, flags):
    out = subprocess.run([cc.ftc_path(), "export", "--format", fmt, *flags], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.mark.parametrize("name", list(CASES))
def test_python_script_agrees_with_ftc_simulate(name, tmp_path, agreement):
    flags = CASES[name]
    script = tmp_path / "loop.py"
    script.write_text(export("python", flags))
    traces = tmp_path / "traces.csv"
    env = dict(os.environ, MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, str(script), str(traces)], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert run.returncode == 0, run.stderr[-2000:]
    assert (tmp_path / "figure4.png").stat().st_size > 1000, "the script plots Figure 4"
    rows = list(csv.DictReader(open(traces)))
    got = json.loads(subprocess.run([cc.ftc_path(), "simulate", "--format", "json", *flags],
                                    capture_output=True, text=True, check=True).stdout)
    assert len(rows) == len(got["t"])
    worst = {}
    for col in ["y", "d_hat", "u2"]:
        a = np.array([float(r[col]) for r in rows])
        b = np.asarray(got[col])
        err = float(np.max(np.abs(a - b)))
        worst[col] = err
        assert err <= 1e-6 * max(1.0, float(np.max(np.abs(b)))), f"{col}: {err:.2e}"
    agreement.append(f"export {name} (bound 1e-6 x max(1, max |trace|)): " + " ".join(f"{k} {v:.1e}" for k, v in worst.items()))


# The MATLAB subset the exporter writes.
KNOWN = {"tf", "minreal", "ss", "connect", "sumblk", "lsim", "zeros", "floor", "unique", "numel", "sum",
         "ismember", "order", "figure", "plot", "hold", "xline", "xlabel", "title", "legend", "sin", "exp",
         "cos", "eps", "end", "function", "for", "if", "else", "isempty", "find", "repmat", "nnz", "connectOptions"}


def tokens(line):
    """MATLAB tokens of one line, comments dropped: a quote opens a string unless it
    follows a value (a name, a number, a closing bracket, a transpose), where it is the
    transpose operator."""
    out, i = [], 0
    while i < len(line):
        c = line[i]
        if c.isspace():
            i += 1
        elif c == "%":
            break
        elif c == "'":
            prev = out[-1] if out else ""
            if prev and (prev[0].isalnum() or prev[0] == "_" or prev in (")", "]", "}", "'")):
                out.append("'")
                i += 1
            else:
                j = line.find("'", i + 1)
                assert j > 0, "unclosed string"
                out.append(line[i:j + 1])
                i = j + 1
        elif c.isalnum() or c == "_" or c == ".":
            j = i
            while j < len(line) and (line[j].isalnum() or line[j] in "_."):
                j += 1
            out.append(line[i:j])
            i = j
        else:
            out.append(c)
            i += 1
    return out


def check_matlab(text):
    """Raises AssertionError naming the line of the first problem."""
    defined = set(re.findall(r"^function\s+(?:\[[^\]]*\]|\w+)\s*=\s*(\w+)", text, re.M))
    assigned = set(re.findall(r"^\s*(\w+)\s*=", text, re.M)) | {
        w for l in re.findall(r"^\s*\[([^\]]*)\]\s*=", text, re.M) for w in re.findall(r"\w+", l)}
    params = {w for l in re.findall(r"^function[^(]*\(([^)]*)\)", text, re.M) for w in re.findall(r"\w+", l)}
    block = []
    for n, raw in enumerate(text.splitlines(), 1):
        try:
            toks = tokens(raw)
        except AssertionError as e:
            raise AssertionError(f"line {n}: {e}: {raw}")
        depth = []
        for t in toks:
            if t in "([{":
                depth.append(t)
            elif t in ")]}":
                assert depth and "([{"[")]}".index(t)] == depth.pop(), f"line {n}: unbalanced '{t}': {raw}"
        assert not depth, f"line {n}: unclosed bracket: {raw}"
        if not toks:
            continue
        head = toks[0]
        if head in ("for", "if", "function"):
            block.append(head)
        elif head == "end" and len(toks) == 1:
            assert block, f"line {n}: 'end' without a block"
            block.pop()
        elif head == "else":
            assert block and block[-1] == "if", f"line {n}: 'else' outside an if"
        else:
            statement = ("=" in toks and toks.index("=") > 0) or (head.isidentifier() and (len(toks) == 1 or toks[1] in ("(", ";")))
            assert statement or (len(toks) == 3 and toks[2] == ";"), f"line {n}: not a statement: {raw}"
            assert toks[-1] in (";", "end") or head in ("figure", "hold") or toks[-1] == ")", f"line {n}: unterminated: {raw}"
        for k, t in enumerate(toks[:-1]):
            if t.isidentifier() and toks[k + 1] == "(" and not (k > 0 and toks[k - 1] == "@"):
                assert t in KNOWN or t in defined or t in assigned or t in params, f"line {n}: unknown function {t}"
    assert not block, "a block is not closed by 'end'"


@pytest.mark.parametrize("name", list(CASES))
def test_matlab_script_parses(name):
    check_matlab(export("matlab", CASES[name]))


def test_matlab_checker_catches_errors():
    good = export("matlab", [])
    check_matlab(good)
    for old, new in [("lsim(sys, u, tt - tt(1), x0);", "lsim(sys, u, tt - tt(1), x0;"),
                     ("end\n\nfigure;", "\n\nfigure;"),
                     ("xlabel('t [s]');", "xlabel('t [s]);"),
                     ("minreal(", "minreel(")]:
        assert old in good, old
        bad = good.replace(old, new)
        with pytest.raises(AssertionError):
            check_matlab(bad)

"""The Python package as a user gets it: the wheel maturin built, installed
with pip. Its numbers are checked against the ftc command line (the same core:
equal to the bit) and against python-control where it has an answer."""

import json
import subprocess
import threading

import control
import numpy as np
import pytest

import ftc_playground as ftc


def cli(ftc_bin, *args):
    return subprocess.run([ftc_bin, *args], check=True, capture_output=True, text=True).stdout


def test_simulate_returns_every_trace_equal_to_the_cli(ftc_bin):
    run = ftc.simulate(q="1/(0.05s+1)", fault_time=7.5)
    ours = json.loads(cli(ftc_bin, "simulate", "--format", "json", "--q", "1/(0.05s+1)", "--fault-time", "7.5"))
    assert set(ours) <= set(run), set(ours) - set(run)
    for name, col in ours.items():
        assert isinstance(run[name], np.ndarray) and run[name].dtype == np.float64
        np.testing.assert_array_equal(run[name], np.array(col, dtype=float), err_msg=name)
    assert run["t"][-1] == 20.0 and len(run["t"]) == 20001


def test_transfer_functions_from_python_control_are_read_exactly():
    g1 = control.tf([1, 3], [1, 3, 2])
    q = control.tf([1], [0.01, 1])
    a = ftc.simulate(g1=g1, q=q)
    b = ftc.simulate(g1="(s+3)/((s+1)(s+2))", q="1/(0.01s+1)")
    for name in ("y", "u2", "d_hat"):
        np.testing.assert_array_equal(a[name], b[name])
    facts = ftc.analyze(control.tf([2, 6], [1, 3, 2]))
    assert facts["dc_gain"] == 3.0
    with pytest.raises(ftc.FtcError, match="continuous-time"):
        ftc.simulate(g1=control.tf([1], [1, 1], 0.1))


def test_the_blocks_come_back_as_python_control_objects():
    blocks = ftc.blocks(q="1/(0.05s+1)")
    comp = next(v for k, v in blocks.items() if k.startswith("q/G2"))
    assert isinstance(comp, control.TransferFunction)
    # q/G2 = (s+4)(s+5) / ((0.05 s + 1)(s+6)), monic denominator
    expected = control.tf([1, 9, 20], [0.05, 1.3, 6])
    w = np.array([0.1, 1.0, 10.0, 100.0])
    np.testing.assert_allclose(comp(1j * w), expected(1j * w), rtol=1e-13)


def test_bad_input_raises_a_value_error_with_field_and_span():
    with pytest.raises(ftc.FtcError) as e:
        ftc.simulate(g1="(s+3)/((s+1)(s+2)")
    assert isinstance(e.value, ValueError)
    assert (e.value.field, e.value.span, e.value.kind) == ("g1", (6, 7), "syntax")
    assert "^" in str(e.value)
    with pytest.raises(ftc.FtcError) as e:
        ftc.simulate(q="s/(s+1)")
    assert e.value.field == "q" and "improper" in str(e.value)
    with pytest.raises(ftc.FtcError) as e:
        ftc.simulate(dt=1e-9)
    assert e.value.field == "dt"
    with pytest.raises(ftc.FtcError) as e:
        ftc.simulate(gl="1/(s+1)")
    assert "unknown field 'gl'" in str(e.value)
    with pytest.raises(ftc.FtcError) as e:
        ftc.sweep({"k": "0:1:5:log"}, params={"k": 1}, q="k/(0.01s+1)")
    assert e.value.field == "over" and "log" in str(e.value)


@pytest.mark.parametrize("text", ["", "(((", "s^999", "1/0", "1e999", "exp(-s)", "\u00e9", "x" * 5000, "s" * 41 + "+1"], ids=lambda t: repr(t[:12]))
def test_no_input_crosses_as_a_panic(text):
    with pytest.raises(ftc.FtcError):
        ftc.simulate(g1=text)


def test_the_gil_is_released_while_a_run_computes():
    # A run of 2,000,000 samples; the main thread counts while it computes.
    done = threading.Event()

    def work():
        ftc.simulate(t_end=2000, dt=1e-3)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
    t.join()
    assert ticks > 10_000, ticks


def test_a_result_shows_figure_4_in_jupyter():
    run = ftc.simulate()
    svg = run._repr_svg_()
    assert svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
    assert svg.count("<polyline") + svg.count("<path") >= 3, "curves drawn"
    assert run.figure(7) != svg


def test_report_and_goal_are_the_clis(ftc_bin):
    rep = ftc.report(goal="max_error < 1", q="1/(0.05s+1)")
    ours = json.loads(cli(ftc_bin, "report", "--goal", "max_error < 1", "--q", "1/(0.05s+1)"))
    assert rep["metrics"] == ours["metrics"]
    assert rep["goal"]["met"] is True


def test_sweep_columns_equal_the_cli_rows(ftc_bin):
    fields = dict(params={"k": 1, "tau": 0.01}, plant_g1="k*(s+3)/((s+1)(s+2))", q="1/(tau*s+1)", t_end=6, dt=0.01, fault_time=3)
    cols = ftc.sweep({"k": "0.5:1.5:5", "tau": "1e-3:1e-1:4:log"}, metrics=["max_error", "peak_u2", "steady_error"], goal="max_error < 0.3", **fields)
    text = cli(ftc_bin, "sweep", "--params", "k=1.0, tau=0.01", "--plant-g1", fields["plant_g1"], "--q", fields["q"],
               "--t-end", "6", "--dt", "0.01", "--fault-time", "3", "--over", "k=0.5:1.5:5", "--over", "tau=1e-3:1e-1:4:log",
               "--metrics", "max_error,peak_u2,steady_error", "--goal", "max_error < 0.3")
    lines = text.strip().split("\n")
    assert lines[0] == "k,tau,max_error,peak_u2,steady_error,goal_met,error"
    rows = [l.split(",") for l in lines[1:]]
    assert len(rows) == 20 == len(cols["k"])
    for j, name in enumerate(["k", "tau", "max_error", "peak_u2", "steady_error", "goal_met"]):
        np.testing.assert_array_equal(cols[name], np.array([float(r[j]) if r[j] else np.nan for r in rows]), err_msg=name)
    assert cols["error"] == [None] * 20
    assert list(cols["index"]) == list(range(20))


def test_sweep_points_that_fail_are_rows_with_their_error():
    cols = ftc.sweep({"a": [-1.0, 800.0]}, metrics=["max_error"], params={"a": -1}, g1="1/(s-a)", t_end=1000, dt=0.5, fault_time=500)
    assert cols["error"][0] is None and "overflowed" in cols["error"][1]
    assert np.isfinite(cols["max_error"][0]) and np.isnan(cols["max_error"][1])

"""ftc-playground from Python: the exact fault-tolerant-control loop of
"A design method of fault tolerant control systems using fault estimator for
multi-plant systems", its sweeps and Monte Carlo runs.

Every function takes the scenario as keyword arguments named as the scenario's
fields (``g1``, ``g2``, ``q``, ``Q``, ``r1``, ``r2``, ``fault_time``,
``plant_g1``, ``u2_limit``, ``noise_seed``, ``params``, ...; ``FIELDS`` lists
them). A transfer function may be text (``"(s+3)/((s+1)(s+2))"``) or a
``control.TransferFunction``; ``params`` a dict ``{"k": 1.2}``; ``None`` turns
an optional field off. Bad input raises :class:`FtcError`, a ``ValueError``
that carries ``.field``, ``.span`` (byte range in the field's text) and
``.kind``. The GIL is released while a run computes.
"""

import json

from . import _core
from ._core import FtcError, FIELDS, METRICS

__all__ = ["simulate", "report", "analyze", "sweep", "blocks", "figure_svg",
           "FtcError", "FIELDS", "METRICS", "Run"]


def _tf_text(g):
    """A SISO continuous-time ``control.TransferFunction`` as text whose
    numbers read back to the same doubles."""
    if getattr(g, "ninputs", 1) != 1 or getattr(g, "noutputs", 1) != 1:
        raise FtcError("a transfer function here is SISO: this one has %d inputs and %d outputs"
                       % (g.ninputs, g.noutputs))
    dt = getattr(g, "dt", 0)
    if dt not in (0, None, False):
        raise FtcError("a transfer function here is continuous-time (dt = 0), not dt = %r" % (dt,))
    num, den = g.num[0][0], g.den[0][0]

    def poly(c):
        c = [float(x) for x in c]
        n = len(c) - 1
        terms = ["%r*s^%d" % (x, n - i) for i, x in enumerate(c)]
        return "(" + "+".join(terms) + ")"

    return poly(num) + "/" + poly(den)


def _text(key, value):
    """One field's value as the text the scenario reads."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        raise FtcError("%s: a number or text is expected, not %r" % (key, value))
    if key == "params" and isinstance(value, dict):
        return ", ".join("%s=%r" % (k, float(v)) for k, v in value.items())
    if hasattr(value, "num") and hasattr(value, "den"):
        return _tf_text(value)
    if key == "noise_seed":
        return str(int(value))
    if isinstance(value, (int, float)) or hasattr(value, "__float__"):
        return repr(float(value))
    raise FtcError("%s: cannot read %r: give text, a number or a control.TransferFunction" % (key, value))


def _fields(fields):
    out = []
    for key, value in fields.items():
        if key not in FIELDS:
            e = FtcError("unknown field '%s': the fields are %s" % (key, ", ".join(FIELDS)))
            e.field, e.span, e.kind = key, None, "format"
            raise e
        out.append((key, _text(key, value)))
    return out


class Run(dict):
    """Every trace of a run (numpy arrays by name); shows Figure 4 in Jupyter."""

    def __init__(self, traces, fields):
        super().__init__(traces)
        self._fields = fields

    def _repr_svg_(self):
        return _core.figure_svg(self._fields, 4)

    def figure(self, number=4):
        """Figure ``number`` (2, 3, 4 of the paper; 5 recovery, 6 u2, 7 frequency view) as SVG text."""
        return _core.figure_svg(self._fields, int(number))


def simulate(**fields):
    """Every trace of the scenario: a :class:`Run`, a dict of numpy arrays."""
    f = _fields(fields)
    return Run(_core.simulate(f), f)


def report(goal=None, **fields):
    """What ``ftc report`` prints, as a dict: blocks, warnings, metrics, loop poles."""
    return json.loads(_core.report(_fields(fields), goal))


def analyze(expr):
    """Facts about one transfer function (text or control.TransferFunction), as ``ftc analyze``."""
    return json.loads(_core.analyze(expr if isinstance(expr, str) else _tf_text(expr)))


def figure_svg(number=4, **fields):
    """Figure ``number`` of the scenario as SVG text."""
    return _core.figure_svg(_fields(fields), int(number))


def blocks(**fields):
    """The design's blocks (G1, G2, q, Q, q/G2, F1, F2, ...) by name: each a
    ``control.TransferFunction`` when python-control is installed, else a
    ``(num, den)`` pair, highest power first."""
    rep = report(**fields)
    try:
        import control
    except ImportError:
        control = None
    out = {}
    for b in rep["blocks"]:
        num, den = b["num"], b["den"]
        out[b["name"]] = control.tf(num, den) if control is not None else (num, den)
    return out


def _axes(axes):
    """Axes as ``NAME=SPEC`` strings: from a dict (a spec string, or values)
    or a list of such strings."""
    if isinstance(axes, dict):
        out = []
        for name, spec in axes.items():
            if not isinstance(spec, str):
                spec = ",".join(repr(float(v)) for v in spec)
            out.append("%s=%s" % (name, spec))
        return out
    if isinstance(axes, str):
        return [axes]
    return list(axes)


def sweep(axes, metrics=None, goal=None, threads=None, **fields):
    """Runs the scenario over the grid of ``axes`` on every core.

    ``axes``: ``{"k": "0.5:1.5:41", "tau": "1e-3:1e-1:25:log"}`` (the first
    varies slowest), values as a list, or ``["k=0.5:1.5:41", ...]``.
    ``metrics``: names of ``METRICS`` (default max_error, peak_u2, steady_error).
    Returns numpy columns: each axis, each metric (NaN where the run does not
    measure it or the point failed), ``goal_met`` with a goal (1, 0, NaN),
    ``index``, and ``error``, a list of messages (None for a point that ran).
    """
    return _core.sweep(_fields(fields), _axes(axes), list(metrics or []), goal,
                       int(threads or 0), 0, None)

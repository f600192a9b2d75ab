"""The cross-check as tests: one per scenario of crosscheck.py, every trace of
`ftc simulate --format json` within the bound of python-control + solve_ivp.
Run by `bash .ci/x test` (pytest's closing line is counted with the other runners):

    FTC=target/release/ftc python -m pytest -q tests/peers
"""
import time

import pytest

import crosscheck as cc


@pytest.mark.parametrize("sc", cc.SCENARIOS, ids=lambda sc: sc.name)
def test_agrees_with_solve_ivp(sc, agreement):
    start = time.perf_counter()
    result = cc.compare(sc, cc.ftc_path())
    agreement.append(cc.line(sc, result, time.perf_counter() - start))
    wrong = cc.failures(result)
    assert not wrong, f"{sc.about}: " + "; ".join(
        f"{k} off by {result[k][0]:.2e} (bound {result[k][1]:.1e})" for k in wrong)

"""Issue 11's reference tests: each case of beyond.py (fault kinds, repair, the
actuator limit with either estimator input, the conditional trigger) against
`ftc simulate`, every compared trace at every sample within crosscheck.BOUND, and
the trigger time within 1e-12 relative."""
import time

import pytest

import beyond
import crosscheck as cc


@pytest.mark.parametrize("case", beyond.CASES, ids=lambda c: c.name)
def test_beyond_agrees_with_solve_ivp_events(case, agreement):
    start = time.perf_counter()
    result = beyond.compare(case, cc.ftc_path())
    agreement.append(cc.line(case, result, time.perf_counter() - start))
    wrong = cc.failures(result)
    assert not wrong, f"{case.about}: " + "; ".join(
        f"{k} off by {result[k][0]:.2e} (bound {result[k][1]:.1e})" for k in wrong)

"""Prints the cross-check's agreement, scenario by scenario, above pytest's closing line."""
import pytest

import crosscheck as cc

_rows = []


@pytest.fixture(scope="session")
def agreement():
    return _rows


def pytest_terminal_summary(terminalreporter):
    if _rows:
        terminalreporter.section(
            f"max |ftc - python-control + solve_ivp| per trace (bound {cc.BOUND:g} x max(1, max |trace|))", sep="-")
        for row in _rows:
            terminalreporter.write_line(row)

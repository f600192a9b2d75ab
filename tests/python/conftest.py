import os
import pytest


@pytest.fixture(scope="session")
def ftc_bin():
    """The release ftc binary of the cross-check, for comparisons with the CLI."""
    path = os.environ.get("FTC", "./target/release/ftc")
    if not os.path.exists(path):
        pytest.fail("FTC=%s not found: build it with cargo build --release --bin ftc" % path)
    return path

"""The benchmarks' shared measures (scripts/timing.py): their form, never their size."""

from __future__ import annotations

import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
from timing import stalls  # noqa: E402


def test_stalls_reports_a_rate_and_durations_over_the_time_looked_at():
    """Over 50 ms of a busy loop: a rate, durations above the threshold (or none), in order."""
    found = stalls(0.05, longer_than_us=20.0)
    assert set(found) == {"per_s", "median_us", "p90_us", "busy_s"}
    assert found["busy_s"] >= 0.05 and found["per_s"] >= 0.0
    if found["per_s"] > 0:
        assert 20.0 < found["median_us"] <= found["p90_us"]
    else:
        assert found["median_us"] == found["p90_us"] == 0.0

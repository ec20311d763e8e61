"""Regression tests of reviewed defects in fts_tool.verify (one test or group per finding)."""

from __future__ import annotations

import math

import pytest

from fts_tool.verify.common import spread

INF = math.inf


# --- spread: the worst of min/max is taken over the measured values -----------------------

def test_spread_min_skips_an_unmeasured_sample():
    # one unmeasurable bandwidth (None -> NaN) must not hide the lowest one
    s = spread([100.0, None, 200.0], "min")
    assert s.worst == 100.0
    assert s.p50 == 150.0


def test_spread_min_an_infinite_best_is_never_the_worst():
    # an infinite bandwidth (|T| never drops below -3 dB) is the best, not the worst
    assert spread([100.0, INF, 200.0], "min").worst == 100.0


def test_spread_max_skips_an_unmeasured_sample():
    assert spread([1e-6, float("nan"), 3e-6], "max").worst == 3e-6


def test_spread_max_an_infinite_worst_stays_unbounded():
    # an unstable Monte-Carlo sample's error is recorded as inf: the worst is unbounded (None)
    s = spread([1e-6, INF, 3e-6], "max")
    assert s.worst is None
    assert s.p50 == 2e-6


def test_spread_only_unmeasured_values():
    assert spread([None, float("nan")], "min").worst is None

"""The running median and mean identify uses (fts_tool/ident/_filters.py) against
scipy.ndimage's median_filter (same windows, ranks and edges) and against direct window sums
(scipy's uniform_filter1d is itself a running sum: on values spanning 1e-26 to 1 it is off by
2e-7 even at size 1)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import median_filter

from fts_tool.ident._filters import running_mean, running_median

SIZES = (1, 2, 3, 4, 5, 9, 16, 33, 51, 52)
PAD = {"nearest": "edge", "mirror": "reflect"}


@pytest.mark.parametrize("n", [2, 3, 5, 14, 51, 52, 400])
@pytest.mark.parametrize("mode", ["nearest", "mirror"])
def test_running_median_is_scipys_median_filter(n, mode):
    rng = np.random.default_rng(n)
    x = rng.standard_normal(n) * np.exp(rng.uniform(-30, 0, n))
    x[rng.integers(0, n, n // 3)] = x[0]  # ties
    for size in (*SIZES, n):
        if mode == "mirror" and size > n:  # scipy's mirror past one reflection differs
            continue
        assert np.array_equal(running_median(x, size, mode),
                              median_filter(x, size=size, mode=mode)), size


@pytest.mark.parametrize("n", [2, 5, 14, 52, 400])
@pytest.mark.parametrize("mode", ["nearest", "mirror"])
def test_running_mean_is_the_direct_window_mean(n, mode):
    rng = np.random.default_rng(n)
    x = np.exp(rng.uniform(-60, 0, n))  # variances over 26 decades
    for size in (*SIZES, n):
        if mode == "mirror" and size > n:
            continue
        p = np.pad(x, (size // 2, size - 1 - size // 2), mode=PAD[mode])
        direct = np.lib.stride_tricks.sliding_window_view(p, size).mean(axis=-1)
        assert running_mean(x, size, mode) == pytest.approx(direct, rel=1e-12), size


def test_running_mean_along_an_axis_and_a_small_variance_beside_a_large_one():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 1, (200, 3, 2))
    p = np.pad(x, ((4, 4), (0, 0), (0, 0)), mode="edge")
    direct = np.lib.stride_tricks.sliding_window_view(p, 9, axis=0).mean(axis=-1)
    assert running_mean(x, 9, "nearest", axis=0) == pytest.approx(direct, rel=1e-13)
    v = np.full(3000, 1e-20)
    v[1000:1010] = 1e-6  # a resonance's variance: a running sum would carry its rounding on
    assert running_mean(v, 9)[2000] == pytest.approx(1e-20, rel=1e-12)


def test_bad_windows_are_refused():
    with pytest.raises(ValueError, match="at least 1 line"):
        running_median(np.ones(5), 0)
    with pytest.raises(ValueError, match="'nearest' or 'mirror'"):
        running_mean(np.ones(5), 3, "wrap")

# SPDX-License-Identifier: Apache-2.0
"""acttok.metrics on NumPy arrays, checked against the formulas computed with NumPy."""
from __future__ import annotations

import numpy as np
import pytest

import acttok
import acttok.metrics
from acttok import metrics


def test_the_module_lists_every_native_metric():
    from acttok import _acttok
    assert sorted(metrics.__all__) == sorted(n for n in dir(_acttok.metrics) if not n.startswith("_"))
    assert acttok.metrics.a_vi is metrics.a_vi


def test_smoothness_metrics_are_mean_l1_of_differences():
    x = np.random.default_rng(0).normal(size=(30, 4))
    assert metrics.a_vi(x) == pytest.approx(np.abs(np.diff(x, 2, axis=0)).sum(axis=1).mean(), rel=1e-12)
    assert metrics.a_ai(x) == pytest.approx(np.abs(np.diff(x, 3, axis=0)).sum(axis=1).mean(), rel=1e-12)
    demos = [x, 2 * x]
    assert metrics.task_complexity(demos) == pytest.approx(1.5 * metrics.a_vi(x), rel=1e-12)
    assert metrics.instability([3 * x], demos) == pytest.approx(1.5 * metrics.a_vi(x), rel=1e-12)
    assert metrics.instability([3 * x], 1.0, metric="a_ai") == pytest.approx(3 * metrics.a_ai(x) - 1.0, rel=1e-12)
    with pytest.raises(acttok.InvalidInput, match=r"a_ai"):
        metrics.a_ai(x[:3])


def test_reconstruction():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    r = metrics.reconstruction(a, b)
    e = np.abs(a - b)
    assert r["mae"] == pytest.approx(e.mean()) and r["max_abs"] == pytest.approx(e.max())
    assert r["rmse"] == pytest.approx(np.sqrt(((a - b) ** 2).mean()))
    np.testing.assert_allclose(r["dim_std_abs"], e.std(axis=0), rtol=1e-12)
    with pytest.raises(acttok.InvalidInput, match=r"20x3.*20x2|shapes"):
        metrics.reconstruction(a, b[:, :2])


def test_token_stats_and_compression():
    codes = [[1, 2, 3], [4], [5, 6], [7, 8, 9, 10]]
    s = metrics.token_stats(codes)
    assert (s["count"], s["min"], s["max"]) == (4, 1, 4)
    assert s["mean"] == pytest.approx(2.5) and s["p50"] == pytest.approx(np.percentile([3, 1, 2, 4], 50))
    assert s["histogram"] == [1, 1, 1, 1]
    assert metrics.token_stats([3, 1, 2, 4]) == s
    chunks = [np.zeros((5, 2))] * 4
    assert metrics.compression_ratio(chunks, codes) == pytest.approx(40 / 10)


def test_success_under_l1_and_wilson():
    truth = np.zeros((10, 2))
    pred = np.zeros((10, 2))
    pred[:4, 0] = 0.25  # L1 error 0.25 at 4 of 10 steps
    out = metrics.success_under_l1(pred, truth, thresholds=[0.2, 0.3])
    assert [(o["threshold"], o["successes"], o["trials"]) for o in out] == [(0.2, 6, 10), (0.3, 10, 10)]
    assert out[1]["ci"][1] == 1.0
    lo, hi = metrics.wilson_interval(6, 10)
    assert out[0]["ci"] == pytest.approx((lo, hi)) and 0 < lo < 0.6 < hi < 1
    with pytest.raises(acttok.InvalidInput, match=r"threshold 0 is -1"):
        metrics.success_under_l1(pred, truth, thresholds=[-1.0])

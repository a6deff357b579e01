# SPDX-License-Identifier: Apache-2.0
"""Metrics of include/acttok/metrics/ on NumPy arrays (A-VI, A-AI, task complexity, instability, reconstruction
error, token statistics, compression ratio, success under L1 thresholds, Wilson intervals, correlation), so that
`import acttok.metrics` works like `from acttok import metrics`."""
from ._acttok import metrics as _native

a_vi = _native.a_vi
a_ai = _native.a_ai
task_complexity = _native.task_complexity
instability = _native.instability
reconstruction = _native.reconstruction
token_stats = _native.token_stats
compression_ratio = _native.compression_ratio
success_under_l1 = _native.success_under_l1
wilson_interval = _native.wilson_interval
pearson_correlation = _native.pearson_correlation

__all__ = ["a_vi", "a_ai", "task_complexity", "instability", "reconstruction", "token_stats", "compression_ratio",
           "success_under_l1", "wilson_interval", "pearson_correlation"]

# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures of the Python tests: paths in the source tree, smooth synthetic episodes, the acttok tool."""
from __future__ import annotations

import os
import pathlib
import shutil
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))  # fast_reference


def smooth_episodes(seed: int, count: int, dims: int, steps=(40, 90), amplitude: float = 1.0) -> list[np.ndarray]:
    """Random-walk-plus-sines episodes, like robot actions: smooth, a few dominant frequencies."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(steps[0], steps[1]))
        t = np.linspace(0, 1, n)[:, None]
        freq = rng.uniform(0.5, 3.0, size=(1, dims))
        phase = rng.uniform(0, 2 * np.pi, size=(1, dims))
        walk = np.cumsum(rng.normal(scale=0.02, size=(n, dims)), axis=0)
        out.append(amplitude * (0.6 * np.sin(2 * np.pi * freq * t + phase) + walk))
    return out


def chunks_of(episodes: list[np.ndarray], horizon: int) -> np.ndarray:
    """Every non-overlapping full (horizon, D) window of the episodes, stacked."""
    return np.stack([e[s:s + horizon] for e in episodes for s in range(0, e.shape[0] - horizon + 1, horizon)])


@pytest.fixture(scope="session")
def episodes() -> list[np.ndarray]:
    return smooth_episodes(seed=7, count=24, dims=3)


@pytest.fixture(scope="session")
def tool() -> str:
    """The acttok command-line tool (the C++ side of the parity tests): ACTTOK_TOOL, else build/examples/acttok."""
    path = os.environ.get("ACTTOK_TOOL") or str(ROOT / "build" / "examples" / "acttok")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        pytest.skip(f"the acttok tool is not built at {path} (set ACTTOK_TOOL); C++ parity tests skipped")
    return path


@pytest.fixture
def small_hf_dir() -> str:
    return str(FIXTURES / "hf_acttok_small")


def has_tool(name: str) -> bool:
    return shutil.which(name) is not None

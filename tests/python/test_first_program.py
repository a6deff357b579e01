# SPDX-License-Identifier: Apache-2.0
"""The first program of docs/python.md runs and round-trips its chunks."""
import re
import subprocess
import sys

from conftest import ROOT


def test_first_program_runs():
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "first_program.py")], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    m = re.fullmatch(r"fast-hf: (\d+\.\d) tokens per chunk, max \|error\| (\d\.\d{3})\n", done.stdout)
    assert m, done.stdout
    assert 1 <= float(m.group(1)) <= 70 and float(m.group(2)) < 0.3  # rounding at γ = 10 only

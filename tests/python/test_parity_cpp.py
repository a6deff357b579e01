# SPDX-License-Identifier: Apache-2.0
"""Every paradigm from Python against the C++ library on the same data, through the acttok tool: the fitted
tokenizer files are equal, and the ids and decoded arrays of the same chunks are equal."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import acttok
from conftest import chunks_of, smooth_episodes

HORIZON = 8
PARADIGMS = acttok.paradigms()  # the registry: a paradigm added there is covered here


def write_csv(path, episodes):
    dims = episodes[0].shape[1]
    with open(path, "w", encoding="utf-8") as f:
        f.write("episode,t," + ",".join(f"a{d}" for d in range(dims)) + "\n")
        for k, e in enumerate(episodes):
            for t, row in enumerate(e):
                f.write(f"{k},{t}," + ",".join(repr(float(v)) for v in row) + "\n")


def run(tool, *args, stdin=None):
    done = subprocess.run([tool, *args], input=stdin, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    folder = tmp_path_factory.mktemp("parity")
    train = smooth_episodes(seed=21, count=12, dims=3, steps=(50, 80))
    # CSV holds repr() values, which read back to the same doubles; evaluate on chunks written one per episode so
    # that `acttok encode` cuts exactly these chunks (windows of the training data: inside every fitted range).
    write_csv(folder / "train.csv", train)
    chunks = chunks_of(train, HORIZON)[::3]
    write_csv(folder / "chunks.csv", list(chunks))
    return folder, train, chunks


@pytest.mark.parametrize("paradigm", PARADIGMS)
def test_fit_encode_decode_equal_the_cpp_tool(tool, data, paradigm):
    folder, train, chunks = data
    cpp_file = folder / f"{paradigm}.json"
    run(tool, "fit", "--paradigm", paradigm, "--data", str(folder / "train.csv"), "--out", str(cpp_file),
        "--horizon", str(HORIZON), "--stride", "1", "--vocab-size", "300", "--threads", "2")
    options = {"horizon": HORIZON, "stride": 1}
    if "vocab_size" in acttok.options(paradigm):
        options["vocab_size"] = 300
    ours = acttok.fit(paradigm, train, threads=2, **options)
    assert ours.to_json() == json.loads(cpp_file.read_text(encoding="utf-8"))

    lines = run(tool, "encode", "--tokenizer", str(cpp_file), "--data", str(folder / "chunks.csv"),
                "--horizon", str(HORIZON)).splitlines()
    cpp_codes = [json.loads(line) for line in lines]
    codes = ours.encode_batch(chunks)
    if ours.is_discrete:
        assert codes == cpp_codes
    else:
        assert [c.tolist() for c in codes] == cpp_codes

    table = run(tool, "decode", "--tokenizer", str(cpp_file), "--horizon", str(HORIZON), stdin="\n".join(lines))
    rows = np.array([[float(v) for v in line.split(",")[2:]] for line in table.splitlines()[1:]])
    decoded = ours.decode_batch(codes, time_horizon=HORIZON)
    np.testing.assert_array_equal(np.concatenate(list(decoded)), rows)

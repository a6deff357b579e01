#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Writes the seed corpora of the acttok fuzz targets into a build directory (never into the repository).

Usage: /usr/bin/python3 tests/fuzz/generate_corpus.py <fuzz build dir> <corpus root>

  <fuzz build dir>  the CMake build with -DACTTOK_BUILD_FUZZERS=ON; its tests/fuzz/acttok_fuzz_seeds writes the
                    seeds that need acttok itself: codes of the targets' own fitted tokenizers, saved tokenizer
                    files of every paradigm, Hugging Face directories, CSV files
  <corpus root>     gets one directory per target, fuzz_<name>/

This script adds what NumPy and h5py write best (.npy of every supported dtype, order and version, .npz archives,
robomimic-layout HDF5 files), the committed reader fixtures (tests/fixtures/io_*) and Hugging Face fixture
directories, and every saved crasher under tests/fuzz/regressions/<target>/. Needs Debian's python (numpy, h5py).
"""

import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
import zipfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.join(HERE, "..", "fixtures")
REGRESSIONS = os.path.join(HERE, "regressions")
MAX_SEED = 16384  # the load targets run with -max_len=16384 (.ci/fuzz)


class Seeds:
    def __init__(self, root, target):
        self.dir = os.path.join(root, target)
        os.makedirs(self.dir, exist_ok=True)
        self.count = 0

    def add(self, data, name=None):
        self.count += 1
        with open(os.path.join(self.dir, name or "py_%03d" % self.count), "wb") as f:
            f.write(data)


def walk(n, d, seed):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0.0, 0.05, size=(n, d)), axis=0)


def npy_bytes(array, version=None):
    buffer = io.BytesIO()
    if version is None:
        np.save(buffer, array)
    else:
        np.lib.format.write_array(buffer, array, version=version)
    return buffer.getvalue()


def npz_bytes(*args, **kwds):
    # np.savez stamps members with the local time; pin it so the seeds are reproducible.
    original = time.localtime
    time.localtime = lambda *a: time.struct_time((1980, 1, 1, 0, 0, 0, 1, 1, -1))
    try:
        buffer = io.BytesIO()
        np.savez(buffer, *args, **kwds)
        return buffer.getvalue()
    finally:
        time.localtime = original


def numpy_seeds(root):
    # fuzz_npy: first byte 0 = .npy, 1 = .npz.
    out = Seeds(root, "fuzz_npy")
    a = walk(5, 3, 1)
    for array in (a, a.astype("<f4"), a.astype(">f8"), np.asfortranarray(a), (a * 100).astype("<i2"),
                  (a * 100).astype(">i8"), np.abs(a * 100).astype("u1"), np.stack([a, a + 1.0])):
        out.add(b"\x00" + npy_bytes(array))
    out.add(b"\x00" + npy_bytes(a, version=(2, 0)))
    out.add(b"\x00" + npy_bytes(a, version=(3, 0)))
    out.add(b"\x01" + npz_bytes(walk(4, 2, 2), walk(3, 2, 3)))
    out.add(b"\x01" + npz_bytes(actions=np.stack([walk(3, 2, 4), walk(3, 2, 5)]), obs=np.zeros(3)))
    for name in sorted(os.listdir(FIXTURES)):
        if name.startswith("io_") and name.endswith(".npy"):
            out.add(b"\x00" + open(os.path.join(FIXTURES, name), "rb").read(), "fixture_" + name)
        if name.startswith("io_") and name.endswith(".npz"):
            out.add(b"\x01" + open(os.path.join(FIXTURES, name), "rb").read(), "fixture_" + name)
    return out.count


def hdf5_seeds(root):
    out = Seeds(root, "fuzz_hdf5")
    path = os.path.join(out.dir, "tmp.hdf5")
    variants = [
        [("demo_0", walk(4, 3, 6)), ("demo_1", walk(2, 3, 7))],
        [("demo_2", walk(3, 2, 8).astype("<f4")), ("demo_10", walk(3, 2, 9).astype("<f4"))],
        [("demo_0", walk(1, 1, 10))],
    ]
    for demos in variants:
        # libver "latest" gives the smallest files (compact superblock and object headers): short inputs fuzz faster.
        with h5py.File(path, "w", libver="latest", track_order=False) as f:
            data = f.create_group("data")
            for name, actions in demos:
                data.create_group(name).create_dataset("actions", data=actions, track_times=False)
        with open(path, "rb") as f:
            out.add(f.read())
    os.remove(path)
    for name in sorted(os.listdir(FIXTURES)):
        if name.startswith("io_") and (name.endswith(".hdf5") or name.endswith(".h5")):
            out.add(open(os.path.join(FIXTURES, name), "rb").read(), "fixture_" + name)
    return out.count


def fixture_seeds(root):
    csv = Seeds(root, "fuzz_csv")
    for name in sorted(os.listdir(FIXTURES)):
        if name.startswith("io_") and name.endswith(".csv"):
            csv.add(open(os.path.join(FIXTURES, name), "rb").read(), "fixture_" + name)
    # fuzz_hf_load mode 3: tokenizer.json, processor_config.json and tokenizer_config.json joined by "\n---\n".
    hf = Seeds(root, "fuzz_hf_load")
    for name in sorted(os.listdir(FIXTURES)):
        d = os.path.join(FIXTURES, name)
        if name.startswith("hf_") and os.path.isdir(d):
            parts = []
            for part in ("tokenizer.json", "processor_config.json", "tokenizer_config.json"):
                p = os.path.join(d, part)
                parts.append(open(p, "rb").read() if os.path.exists(p) else b"")
            if len(parts[0]) > MAX_SEED:
                continue  # big vocabularies slow every execution down; the small fixtures cover the format
            hf.add(b"\x03" + b"\n---\n".join(parts), "fixture_" + name)
            hf.add(b"\x00\x00\x00\x00\x00" + parts[0], "fixture_tokenizer_" + name)
    return csv.count + hf.count


def hostile_seeds(root):
    """Structure-aware seeds for the sizes a hostile input can claim: nesting a quarter of a million deep (through
    expand_nesting's 0x01/0x02 markers), codes of 100,000 ids (the token repeat escape), negative and huge decode
    options, and saved files whose dims, horizon or ids say 1e9 or 2^31 - 1."""
    n = 0
    deep = b"\x01\xa0\x0f\x02\xa0\x0f"  # 4000 · 64 = 256,000 '[' then as many ']'
    load = Seeds(root, "fuzz_tokenizer_load")
    for mode in (b"\x00", b"\x02"):
        load.add(mode + b'{"format":"acttok","version":1,"checksum":"x","tokenizer":' + deep + b"}")
    saved = [f for f in sorted(os.listdir(load.dir)) if not f.startswith("py_")]
    for name in saved[:4]:
        text = open(os.path.join(load.dir, name), "rb").read()[1:]
        for field in (b"dims", b"horizon", b"max_length", b"vocab_size"):
            if b'"' + field + b'"' in text:
                load.add(b"\x02" + re.sub(b'"' + field + b'": *-?[0-9]+', b'"' + field + b'":1000000000', text, count=1))
                load.add(b"\x02" + re.sub(b'"' + field + b'": *-?[0-9]+', b'"' + field + b'":-5', text, count=1))
    n += load.count
    hf = Seeds(root, "fuzz_hf_load")
    hf.add(b"\x00\x00\x00\x00\x00" + b'{"model":' + deep + b"}")
    hf.add(b"\x01" + b'{"scale":10,"vocab_size":1024,"min_token":0,"time_horizon":' + deep + b"}")
    small = os.path.join(FIXTURES, "hf_acttok_small", "tokenizer.json")
    if os.path.exists(small):
        tokenizer = json.load(open(small))
        first = next(iter(tokenizer["model"]["vocab"]))
        for big in (2147483647, 50000000):
            tokenizer["model"]["vocab"][first] = big
            hf.add(b"\x00\x00\x00\x00\x00" + json.dumps(tokenizer).encode())
    n += hf.count
    repeat = b"\xff\xff\x40\x06\x05\x00"  # id 5, 1600 · 64 = 102,400 times
    options = [b"\x00", b"\x01", b"\x02", b"\x11\xfd\xff\xff\xff", b"\x11\x00\x00\x00\x00",
               b"\x12\x00\xca\x9a\x3b", b"\x21\x00\xca\x9a\x3b", b"\x40\x00\xca\x9a\x3b"]
    for target in ("fuzz_bpe_decode", "fuzz_hf_bpe_decode", "fuzz_vq_decode", "fuzz_binning_decode"):
        out = Seeds(root, target)
        for o in options:
            out.add(o + repeat)
            out.add(o + b"\x05\x00\x06\x00")
        n += out.count
    flow = Seeds(root, "fuzz_fourier_flow_decode")
    for o in options:
        flow.add(bytes([o[0] | 0x80]) + o[1:] + b"\x90\xff\x40\x06")  # one small value, repeated 102,400 times
    return n + flow.count


def regression_seeds(root):
    n = 0
    if not os.path.isdir(REGRESSIONS):
        return 0
    for target in sorted(os.listdir(REGRESSIONS)):
        src = os.path.join(REGRESSIONS, target)
        if not os.path.isdir(src):
            continue
        dst = Seeds(root, target).dir
        for name in sorted(os.listdir(src)):
            shutil.copyfile(os.path.join(src, name), os.path.join(dst, "regression_" + name))
            n += 1
    return n


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    build, root = sys.argv[1], sys.argv[2]
    os.makedirs(root, exist_ok=True)
    seeds_exe = os.path.join(build, "tests", "fuzz", "acttok_fuzz_seeds")
    subprocess.run([seeds_exe, root], check=True)
    counts = {
        "numpy": numpy_seeds(root),
        "hdf5": hdf5_seeds(root),
        "fixtures": fixture_seeds(root),
        "hostile": hostile_seeds(root),
        "regressions": regression_seeds(root),
    }
    print("generate_corpus: " + ", ".join("%s %d" % kv for kv in counts.items()) + " under " + root)


if __name__ == "__main__":
    main()

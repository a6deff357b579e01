# SPDX-License-Identifier: Apache-2.0
"""acttok.hf.UniversalActionProcessor against the reference FAST pipeline users run (scipy.fft DCT norm="ortho",
NumPy rounding, then the Hugging Face `tokenizers` engine from PyPI), side by side in one run on the same chunks:
encode and decode of (B, H, D) batches, fit, and the Python overhead of a one-chunk call. Prints the ratios.

    python3 bench/python/bench_python.py [--batch 1024] [--horizon 10] [--dims 7] [--fit-chunks 100000] [--reps 5]

Needs the acttok package (pip install . or PYTHONPATH=<build>/python) and tests/python/requirements.txt.
Both sides run on one core (threads=1; the engine's RAYON_NUM_THREADS=1), so ratios are per core. Every timed encode
repetition gets a batch neither side has encoded before, as in a training pass: the engine keeps a word cache that a
repeated batch would find warm.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import platform
import sys
import tempfile
import time

os.environ.setdefault("RAYON_NUM_THREADS", "1")  # before the engine starts its thread pool
os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")

import numpy as np  # noqa: E402

import acttok  # noqa: E402
from acttok.hf import UniversalActionProcessor  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "python"))
from fast_reference import ReferenceFast, reference_fit, write_reference_directory  # noqa: E402


def chunks(seed: int, count: int, horizon: int, dims: int) -> np.ndarray:
    """Smooth normalized action chunks: sines of a few frequencies plus a random walk, in about [-1, 1]."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, horizon)[None, :, None]
    freq = rng.uniform(0.2, 1.5, size=(count, 1, dims))
    phase = rng.uniform(0, 2 * np.pi, size=(count, 1, dims))
    walk = np.cumsum(rng.normal(scale=0.03, size=(count, horizon, dims)), axis=1)
    return 0.6 * np.sin(2 * np.pi * freq * t + phase) + walk


def best(fn, reps: int) -> float:
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def best_over(fn, inputs) -> float:
    """The fastest of fn(x) over inputs: each repetition gets chunks of its own, as a training pass does, so that no
    word cache (the engine keeps one) is warm from the repetition before."""
    times = []
    for x in inputs:
        start = time.perf_counter()
        fn(x)
        times.append(time.perf_counter() - start)
    return min(times)


def row(name: str, ours: float, theirs: float, unit: str, target: float | None) -> None:
    ratio = theirs / ours
    goal = f"  (target >= {target:g}x)" if target else ""
    print(f"{name:<34} acttok {ours * 1e3:9.2f} ms   reference {theirs * 1e3:9.2f} ms   {ratio:6.1f}x {unit}{goal}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--horizon", type=int, default=10)
    ap.add_argument("--dims", type=int, default=7)
    ap.add_argument("--fit-chunks", type=int, default=100_000)
    ap.add_argument("--vocab-size", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}; Python {platform.python_version()}, acttok "
          f"{acttok.__version__}, numpy {np.__version__}")
    train = chunks(1, args.fit_chunks, args.horizon, args.dims)
    batch = chunks(2, args.batch, args.horizon, args.dims)

    def unseen(k: int) -> list[np.ndarray]:
        """The k-th set of timed batches, one per repetition, none encoded by either side before."""
        return [chunks(1000 * (k + 1) + r, args.batch, args.horizon, args.dims) for r in range(args.reps)]

    # fit: the same chunks on both sides, one run each (it is long); the vocabularies must agree.
    start = time.perf_counter()
    ours = UniversalActionProcessor.fit(list(train), scale=10, vocab_size=args.vocab_size, threads=1)
    fit_ours = time.perf_counter() - start
    start = time.perf_counter()
    engine, min_token = reference_fit(list(train), scale=10, vocab_size=args.vocab_size)
    fit_theirs = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as d:
        write_reference_directory(d, engine, 10, args.vocab_size, min_token)
        ref = ReferenceFast.from_directory(d)
        theirs_proc = UniversalActionProcessor.from_pretrained(d, threads=1)
    ids = ours(batch)
    same = ids == ref.encode(batch) == theirs_proc(batch)
    print(f"chunks (B, H, D) = ({args.batch}, {args.horizon}, {args.dims}), a new batch per repetition "
          f"({args.reps}); fit on {args.fit_chunks} chunks, "
          f"vocab {args.vocab_size}; {np.mean([len(i) for i in ids]):.1f} tokens per chunk; ids identical: {same}")
    if not same:
        sys.exit("the ids differ from the reference pipeline's")

    row("fit", fit_ours, fit_theirs, "", 10)
    for k, dtype in enumerate((np.float64, np.float32)):
        name = np.dtype(dtype).name
        # each reference mode on batches of its own; acttok keeps no cache, so it runs first on the same ones
        modes = (("processor loop", ref.encode_one_by_one), ("engine encode_batch", ref.encode))
        for j, (mode, theirs) in enumerate(modes):
            timed = [b.astype(dtype) for b in unseen(2 * k + j)]
            enc_ours = best_over(ours, timed)
            enc_theirs = best_over(theirs, timed)
            row(f"encode {name} ({mode})", enc_ours, enc_theirs, "", 20)
            if not all(ours(b) == theirs(b) for b in timed):
                sys.exit(f"the ids of the timed {name} batches differ from the reference pipeline's")
    dec_ours = best(lambda: ours.decode(ids, time_horizon=args.horizon, action_dim=args.dims), args.reps)
    dec_theirs = best(lambda: ref.decode(ids, args.horizon, args.dims), args.reps)
    row("decode", dec_ours, dec_theirs, "", 20)

    # The Python overhead of a one-chunk call: its time minus the per-chunk time of a batch (the C++ work).
    tok = ours.tokenizer
    one = batch[0]
    n = 20000
    per_batch_chunk = best(lambda: tok.encode_batch(batch, threads=1), args.reps) / args.batch
    start = time.perf_counter()
    for _ in range(n):
        tok.encode(one)
    single = (time.perf_counter() - start) / n
    start = time.perf_counter()
    for _ in range(n):
        ours(one[None])
    processor_single = (time.perf_counter() - start) / n
    start = time.perf_counter()
    for _ in range(n):
        tok.dims  # noqa: B018  (a bound property: nanobind's call overhead alone)
    prop = (time.perf_counter() - start) / n
    print(f"one chunk: Tokenizer.encode {single * 1e6:.2f} us, processor call {processor_single * 1e6:.2f} us, "
          f"C++ work per chunk {per_batch_chunk * 1e6:.2f} us -> Python overhead {(single - per_batch_chunk) * 1e6:.2f} "
          f"us (Tokenizer.encode), {(processor_single - per_batch_chunk) * 1e6:.2f} us (processor; target <= 2 us); "
          f"a nanobind property read {prop * 1e9:.0f} ns")


if __name__ == "__main__":
    main()

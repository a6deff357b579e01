# SPDX-License-Identifier: Apache-2.0
# acttok: the peer comparison (run it through bench/peer/run). On identical inputs, in one run: acttok's dct2 vs
# scipy.fft.dct, and acttok's native BPE vs the Hugging Face tokenizers engine (npm tokenizers@0.23.2, Node.js 20)
# for training and encoding. Checks that the outputs agree, prints the ratios against the targets, and writes
# them as JSON (--json).
#
# Inputs are FAST-like: random-walk action chunks in about [-1, 1] (50 steps x 14 dims), orthonormal DCT along
# time, round(10 x) -> 700 integer symbols per chunk. The DCT comparison transforms the same chunks.
import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import scipy.fft

BASE_CHAR = 0x4E00  # symbol s -> chr(BASE_CHAR + s - lo): CJK ideographs, never whitespace, one UTF-16 unit each


def trajectories(rng, n, h, d):
    start = rng.uniform(-0.5, 0.5, size=(n, 1, d))
    steps = rng.normal(0.0, 0.05, size=(n, h, d))
    return np.clip(start + np.cumsum(steps, axis=1), -1.5, 1.5)


def symbols_of(x):
    return np.around(10.0 * scipy.fft.dct(x, type=2, axis=1, norm="ortho")).astype(np.int32).reshape(len(x), -1)


def write_sequences(path, seqs):
    with open(path, "wb") as f:
        np.array([len(seqs)], dtype=np.int32).tofile(f)
        lengths = np.full((len(seqs), 1), seqs.shape[1], dtype=np.int32)
        np.concatenate([lengths, seqs], axis=1).astype(np.int32).tofile(f)


def write_words(path, seqs, lo):
    with open(path, "w", encoding="utf-8") as f:
        for s in seqs:
            f.write("".join(chr(BASE_CHAR + int(v) - lo) for v in s))
            f.write("\n")


def timed_run(cmd, env=None):
    """Runs cmd under /usr/bin/time -v; returns (stdout JSON, peak RSS in MiB, wall seconds)."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1)) / 1024.0
    line = [l for l in p.stdout.splitlines() if l.startswith("{")][-1]
    return json.loads(line), rss, wall


def hf_merges(path):
    """The Hugging Face model's merges as pairs of base-symbol tuples."""
    with open(path, encoding="utf-8") as f:
        model = json.load(f)["model"]
    out = []
    for m in model["merges"]:
        a, b = m.split(" ") if isinstance(m, str) else m
        out.append((tuple(ord(c) - BASE_CHAR for c in a), tuple(ord(c) - BASE_CHAR for c in b)))
    return out


def acttok_merges(path):
    """acttok's merges (ids over the alphabet [0, hi - lo]) as pairs of base-symbol tuples."""
    with open(path) as f:
        j = json.load(f)
    a = j["alphabet"]
    expansion = {i: (i,) for i in range(a["hi"] - a["lo"] + 1)}
    out = []
    for left, right, result in j["merges"]:
        expansion[result] = expansion[left] + expansion[right]
        out.append((expansion[left], expansion[right]))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--driver", required=True)
    ap.add_argument("--node-path", required=True, help="node_modules holding tokenizers@0.23.2")
    ap.add_argument("--work", required=True)
    ap.add_argument("--sequences", type=int, default=20000)
    ap.add_argument("--dct-chunks", type=int, default=8192)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--big", type=int, default=0, help="also train acttok alone on this many sequences (e.g. 1000000)")
    ap.add_argument("--json", help="write the measurements here")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    w = lambda name: os.path.join(args.work, name)
    h, d = 50, 14
    rng = np.random.default_rng(20250101)
    x = trajectories(rng, max(args.sequences, args.dct_chunks), h, d)
    results = {}

    # ---- DCT: acttok dct2.forward_batch vs scipy.fft.dct(x, axis=1, norm="ortho"), same [N, 50, 14] doubles ----
    n = args.dct_chunks
    xd = np.ascontiguousarray(x[:n])
    xd.tofile(w("dct_x.f64"))
    times = []
    for _ in range(args.reps):  # CPU time of this process (scipy.fft runs on one thread by default, workers=1)
        t0 = time.process_time()
        want = scipy.fft.dct(xd, type=2, axis=1, norm="ortho")
        times.append(time.process_time() - t0)
    scipy_s = float(np.median(times))
    out, _, _ = timed_run([args.driver, "dct", w("dct_x.f64"), str(n), str(h), str(d), "256", str(args.reps),
                           w("dct_y.f64")])
    got = np.fromfile(w("dct_y.f64")).reshape(n, h, d)
    err = float(np.abs(got - want).max())
    results["dct"] = {"chunks": n, "acttok_chunks_per_s": n / out["median_s"], "scipy_chunks_per_s": n / scipy_s,
                      "ratio": scipy_s / out["median_s"], "max_abs_diff": err, "simd_level": out["simd"]}
    if err > 1e-12:
        sys.exit(f"DCT outputs disagree: max |acttok - scipy| = {err}")

    # ---- BPE: the same sequences for both engines ----
    seqs = symbols_of(x[: args.sequences])
    lo = int(seqs.min())
    write_sequences(w("seqs.i32"), seqs)
    write_words(w("words.txt"), seqs, lo)
    env = dict(os.environ, NODE_PATH=args.node_path)
    hf_js = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hf.js")

    # Training, both engines on all cores (their defaults), then peak RSS of each process. The engine's trainer has
    # vocab_size 30000 over the symbols it saw; acttok's alphabet is every symbol of [lo, hi], so it gets the same
    # number of merges with vocab_size 30000 + (unused symbols of [lo, hi]).
    used = len(np.unique(seqs))
    vocab = 30000 + (int(seqs.max()) - lo + 1 - used)
    a_train, a_rss, _ = timed_run([args.driver, "bpe-train", w("seqs.i32"), str(vocab), "0", w("acttok_bpe.json")])
    h_train, h_rss, _ = timed_run(["node", hf_js, "train", w("words.txt"), w("hf_tokenizer.json")], env)
    _, node_rss, _ = timed_run(["node", "-e", "require('tokenizers'); console.log('{}')"], env)
    ma, mh = acttok_merges(w("acttok_bpe.json")), hf_merges(w("hf_tokenizer.json"))
    same_merges = ma == mh
    first_diff = next((i for i, (p, q) in enumerate(zip(ma, mh)) if p != q), min(len(ma), len(mh)))
    results["bpe_train"] = {"sequences": args.sequences, "symbols": int(seqs.size), "acttok_s": a_train["train_s"],
                            "hf_s": h_train["train_s"], "wall_ratio": h_train["train_s"] / a_train["train_s"],
                            "acttok_cpu_s": a_train["train_cpu_s"], "hf_cpu_s": h_train["train_cpu_s"],
                            "ratio": h_train["train_cpu_s"] / a_train["train_cpu_s"],
                            "acttok_rss_mib": a_rss, "hf_rss_mib": h_rss, "node_baseline_rss_mib": node_rss,
                            "rss_ratio": a_rss / h_rss, "acttok_merges": len(ma), "hf_merges": len(mh),
                            "identical_merges": same_merges, "first_difference": first_diff}

    # Encoding on one thread each, with the models just trained (identical merges), identical segmentation.
    one = dict(env, TOKENIZERS_PARALLELISM="false", RAYON_NUM_THREADS="1")
    a_enc, _, _ = timed_run([args.driver, "bpe-encode", w("acttok_bpe.json"), w("seqs.i32"), str(args.reps),
                             w("acttok_pieces.i32")])
    h_enc, _, _ = timed_run(["node", hf_js, "encode", w("hf_tokenizer.json"), w("words.txt"), str(args.reps),
                             w("hf_pieces.i32")], one)
    pa, ph = np.fromfile(w("acttok_pieces.i32"), dtype=np.int32), np.fromfile(w("hf_pieces.i32"), dtype=np.int32)
    results["bpe_encode"] = {"symbols": int(seqs.size), "acttok_symbols_per_s": seqs.size / a_enc["median_s"],
                             "hf_symbols_per_s": seqs.size / h_enc["median_s"],
                             "ratio": h_enc["median_s"] / a_enc["median_s"],
                             "identical_output": bool(pa.shape == ph.shape and (pa == ph).all())}

    if args.big > 0:
        # acttok alone on many sequences (the engine would take hours): peak memory and time. Written in parts.
        path = w("big.i32")
        with open(path, "wb") as f:
            np.array([args.big], dtype=np.int32).tofile(f)
            brng = np.random.default_rng(7)
            for start in range(0, args.big, 20000):
                part = symbols_of(trajectories(brng, min(20000, args.big - start), h, d))
                np.concatenate([np.full((len(part), 1), part.shape[1], dtype=np.int32), part], axis=1).tofile(f)
        b_train, b_rss, b_wall = timed_run([args.driver, "bpe-train", path, "30000", "0", w("big_bpe.json")])
        os.remove(path)
        results["bpe_train_big"] = {"sequences": args.big, "acttok_s": b_train["train_s"], "wall_s": b_wall,
                                    "acttok_rss_mib": b_rss, "merges": b_train["merges"]}

    # ---- report ----
    r = results
    rows = [
        ("DCT 50x14 double, batched", f"{r['dct']['acttok_chunks_per_s']:,.0f} chunks/s",
         f"{r['dct']['scipy_chunks_per_s']:,.0f} chunks/s (scipy)", r["dct"]["ratio"], ">= 3x",
         r["dct"]["ratio"] >= 3 and r["dct"]["acttok_chunks_per_s"] >= 1e6,
         f"max diff {r['dct']['max_abs_diff']:.1e}"),
        (f"BPE train {args.sequences:,} x {seqs.shape[1]}", f"{r['bpe_train']['acttok_cpu_s']:.2f} s CPU",
         f"{r['bpe_train']['hf_cpu_s']:.2f} s CPU (HF)", r["bpe_train"]["ratio"], ">= 10x",
         r["bpe_train"]["ratio"] >= 10,
         f"wall {r['bpe_train']['acttok_s']:.2f} vs {r['bpe_train']['hf_s']:.2f} s; merges identical: {same_merges} "
         f"({len(ma)} vs {len(mh)}, first difference at {first_diff})"),
        ("BPE train peak RSS", f"{a_rss:,.0f} MiB", f"{h_rss:,.0f} MiB (HF; node alone {node_rss:.0f})",
         r["bpe_train"]["rss_ratio"], "<= 0.25x", r["bpe_train"]["rss_ratio"] <= 0.25, ""),
        ("BPE encode, 1 thread", f"{r['bpe_encode']['acttok_symbols_per_s']:,.0f} sym/s",
         f"{r['bpe_encode']['hf_symbols_per_s']:,.0f} sym/s (HF)", r["bpe_encode"]["ratio"], ">= 10x",
         r["bpe_encode"]["ratio"] >= 10, f"identical output: {r['bpe_encode']['identical_output']}"),
    ]
    print(f"{'measure':28} {'acttok':>22} {'peer':>36} {'ratio':>8} {'target':>9}  met   notes")
    for name, a, p, ratio, target, met, note in rows:
        print(f"{name:28} {a:>22} {p:>36} {ratio:8.2f} {target:>9}  {'yes' if met else 'NO ':4}  {note}")
    if "bpe_train_big" in r:
        b = r["bpe_train_big"]
        print(f"BPE train {b['sequences']:,} x 700: {b['acttok_s']:.1f} s, peak RSS {b['acttok_rss_mib']:,.0f} MiB "
              f"(target <= 24 GiB: {'yes' if b['acttok_rss_mib'] <= 24 * 1024 else 'NO'})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    print("ratios: peer time / acttok time (RSS: acttok / peer); times are CPU seconds of each process")
    if not (same_merges and r["bpe_encode"]["identical_output"]):
        sys.exit("outputs disagree (see above)")


if __name__ == "__main__":
    main()

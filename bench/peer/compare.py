# SPDX-License-Identifier: Apache-2.0
# acttok: the peer comparison (run it through bench/peer/run). On identical inputs, in one run: acttok's dct2 vs
# scipy.fft.dct, and acttok's native BPE vs the Hugging Face tokenizers engine (PyPI tokenizers==0.23.2, bench/peer/hf.py)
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


def fast_like_chunks(rng, n, length):
    """FAST-like flattened chunks of 7 dims per frequency row: large low frequencies, mostly small high ones
    (bench/bench_bpe.cpp's generator): round(N(0, 1) * 40 / (1 + i // 7)), clipped to [-120, 120]."""
    scale = 40.0 / (1.0 + np.arange(length) // 7)
    return np.clip(np.rint(rng.normal(size=(n, length)) * scale), -120, 120).astype(np.int32)


def read_codes(path):
    """Per chunk its token count, then the ids (as written by the driver and hf.py encode-ids)."""
    flat, out, p = np.fromfile(path, dtype=np.int32), [], 0
    while p < len(flat):
        out.append(flat[p + 1 : p + 1 + flat[p]].tolist())
        p += 1 + flat[p]
    return out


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
    ap.add_argument("--work", required=True)
    ap.add_argument("--sequences", type=int, default=20000)
    ap.add_argument("--dct-chunks", type=int, default=8192)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--big", type=int, default=0, help="also train acttok alone on this many sequences (e.g. 1000000)")
    ap.add_argument("--chunks", type=int, default=10000, help="test chunks per length for the chunk encode")
    ap.add_argument("--chunk-lengths", default="70,350", help="chunk lengths (symbols) for the chunk encode")
    ap.add_argument("--parts", default="dct,train,encode,chunks", help="which comparisons to run")
    ap.add_argument("--json", help="write the measurements here")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    w = lambda name: os.path.join(args.work, name)
    h, d = 50, 14
    rng = np.random.default_rng(20250101)
    x = trajectories(rng, max(args.sequences, args.dct_chunks), h, d)
    results = {}

    parts = set(args.parts.split(","))
    rows = []
    if "dct" in parts:
        run_dct(args, x, h, d, w, results, rows)
    seqs = symbols_of(x[: args.sequences])
    lo = int(seqs.min())
    write_sequences(w("seqs.i32"), seqs)
    write_words(w("words.txt"), seqs, lo)
    env = dict(os.environ)
    hf_py = [sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), "hf.py")]
    one = dict(env, TOKENIZERS_PARALLELISM="false", RAYON_NUM_THREADS="1")
    same_merges = True
    if "train" in parts or "encode" in parts:
        same_merges = run_train_encode(args, seqs, lo, w, env, one, hf_py, parts, results, rows)
    same_chunks = True
    if "chunks" in parts:
        same_chunks = run_chunks(args, w, one, hf_py, results, rows)
    report(args, results, rows)
    if not (same_merges and same_chunks):
        sys.exit("outputs disagree (see above)")


def run_dct(args, x, h, d, w, results, rows):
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
    r = results
    rows.append(("DCT 50x14 double, batched", f"{r['dct']['acttok_chunks_per_s']:,.0f} chunks/s",
                 f"{r['dct']['scipy_chunks_per_s']:,.0f} chunks/s (scipy)", r["dct"]["ratio"], ">= 3x",
                 r["dct"]["ratio"] >= 3 and r["dct"]["acttok_chunks_per_s"] >= 1e6,
                 f"max diff {r['dct']['max_abs_diff']:.1e}"))


def run_train_encode(args, seqs, lo, w, env, one, hf_py, parts, results, rows):
    # ---- BPE: the same sequences for both engines ----
    # Training, both engines on 2 threads (acttok's threads argument, the engine's RAYON_NUM_THREADS), then peak RSS
    # of each process. The engine's trainer has vocab_size 30000 over the symbols it saw; acttok's alphabet is every
    # symbol of [lo, hi], so it gets the same number of merges with vocab_size 30000 + (unused symbols of [lo, hi]).
    used = len(np.unique(seqs))
    vocab = 30000 + (int(seqs.max()) - lo + 1 - used)
    two = dict(env, RAYON_NUM_THREADS="2")
    a_train, a_rss, _ = timed_run([args.driver, "bpe-train", w("seqs.i32"), str(vocab), "2", w("acttok_bpe.json")])
    h_train, h_rss, _ = timed_run([*hf_py, "train", w("words.txt"), w("hf_tokenizer.json")], two)
    _, base_rss, _ = timed_run([sys.executable, "-c", "import tokenizers; print('{}')"], env)
    ma, mh = acttok_merges(w("acttok_bpe.json")), hf_merges(w("hf_tokenizer.json"))
    same_merges = ma == mh
    first_diff = next((i for i, (p, q) in enumerate(zip(ma, mh)) if p != q), min(len(ma), len(mh)))
    results["bpe_train"] = {"sequences": args.sequences, "symbols": int(seqs.size), "acttok_s": a_train["train_s"],
                            "hf_s": h_train["train_s"], "wall_ratio": h_train["train_s"] / a_train["train_s"],
                            "acttok_cpu_s": a_train["train_cpu_s"], "hf_cpu_s": h_train["train_cpu_s"],
                            "ratio": h_train["train_cpu_s"] / a_train["train_cpu_s"],
                            "acttok_rss_mib": a_rss, "hf_rss_mib": h_rss, "python_baseline_rss_mib": base_rss,
                            "rss_ratio": a_rss / h_rss, "acttok_merges": len(ma), "hf_merges": len(mh),
                            "identical_merges": same_merges, "first_difference": first_diff}
    r = results["bpe_train"]
    rows.append((f"BPE train {args.sequences:,} x {seqs.shape[1]}", f"{r['acttok_cpu_s']:.2f} s CPU",
                 f"{r['hf_cpu_s']:.2f} s CPU (HF)", r["ratio"], ">= 10x", r["ratio"] >= 10,
                 f"merges identical: {same_merges} ({len(ma)} vs {len(mh)}, first difference at {first_diff})"))
    rows.append(("BPE train wall, 2 threads", f"{r['acttok_s']:.2f} s", f"{r['hf_s']:.2f} s (HF)", r["wall_ratio"],
                 ">= 10x", r["wall_ratio"] >= 10, ""))
    rows.append(("BPE train peak RSS", f"{a_rss:,.0f} MiB", f"{h_rss:,.0f} MiB (HF; Python alone {base_rss:.0f})",
                 r["rss_ratio"], "<= 0.25x", r["rss_ratio"] <= 0.25, ""))

    if "encode" in parts:
        # Encoding on one thread each, with the models just trained (identical merges), identical segmentation.
        # 700-symbol words are 2,100 UTF-8 bytes: whether the engine's word cache takes them is measured in the
        # chunk comparison below; here every repetition encodes the same 20,000 words.
        a_enc, _, _ = timed_run([args.driver, "bpe-encode", w("acttok_bpe.json"), w("seqs.i32"), str(args.reps),
                                 w("acttok_pieces.i32")])
        h_enc, _, _ = timed_run([*hf_py, "encode", w("hf_tokenizer.json"), w("words.txt"), str(args.reps),
                                 w("hf_pieces.i32")], one)
        pa, ph = np.fromfile(w("acttok_pieces.i32"), dtype=np.int32), np.fromfile(w("hf_pieces.i32"), dtype=np.int32)
        same = bool(pa.shape == ph.shape and (pa == ph).all())
        results["bpe_encode"] = {"symbols": int(seqs.size), "acttok_symbols_per_s": seqs.size / a_enc["median_s"],
                                 "hf_symbols_per_s": seqs.size / h_enc["median_s"],
                                 "ratio": h_enc["median_s"] / a_enc["median_s"], "identical_output": same}
        r = results["bpe_encode"]
        rows.append(("BPE encode 700, 1 thread", f"{r['acttok_symbols_per_s']:,.0f} sym/s",
                     f"{r['hf_symbols_per_s']:,.0f} sym/s (HF)", r["ratio"], ">= 10x", r["ratio"] >= 10,
                     f"identical output: {same}"))
        same_merges = same_merges and same

    if args.big > 0:
        # acttok alone on many sequences (the engine would take hours): peak memory and time. Written in parts.
        path = w("big.i32")
        with open(path, "wb") as f:
            np.array([args.big], dtype=np.int32).tofile(f)
            brng = np.random.default_rng(7)
            for start in range(0, args.big, 20000):
                part = symbols_of(trajectories(brng, min(20000, args.big - start), 50, 14))
                np.concatenate([np.full((len(part), 1), part.shape[1], dtype=np.int32), part], axis=1).tofile(f)
        b_train, b_rss, b_wall = timed_run([args.driver, "bpe-train", path, "30000", "0", w("big_bpe.json")])
        os.remove(path)
        results["bpe_train_big"] = {"sequences": args.big, "acttok_s": b_train["train_s"], "wall_s": b_wall,
                                    "acttok_rss_mib": b_rss, "merges": b_train["merges"]}
    return same_merges


def run_chunks(args, w, one, hf_py, results, rows):
    # ---- BPE encode of FAST-like chunks: native bpe (a chunk is one word) and hf_bpe (chr, UTF-8, byte level,
    # GPT-2 pieces) against the engine on the same chunks, each codec's model exported to the engine. The engine
    # keeps a word cache (10,000 words by default); it is measured with it ("warm": the same tokenizer for every
    # repetition, so from the second on it may serve the words of the previous one) and without it (cacheCapacity
    # 0). The ratio takes the engine's faster way and both sides' best repetition (CPU seconds).
    same_all = True
    rng = np.random.default_rng(20260101)
    for length in [int(v) for v in args.chunk_lengths.split(",")]:
        train, test = fast_like_chunks(rng, 4000, length), fast_like_chunks(rng, args.chunks, length)
        write_sequences(w(f"chunks{length}_train.i32"), train)
        write_sequences(w(f"chunks{length}_test.i32"), test)
        out_dir = w(f"chunks{length}")
        os.makedirs(out_dir, exist_ok=True)
        a, _, _ = timed_run([args.driver, "chunks-encode", w(f"chunks{length}_train.i32"),
                             w(f"chunks{length}_test.i32"), "-120", "120", str(args.reps), out_dir])
        entry = {"length": length, "chunks": args.chunks}
        for codec in ("native", "hf"):
            e, _, _ = timed_run([*hf_py, "encode-ids", os.path.join(out_dir, f"{codec}_tokenizer.json"),
                                 os.path.join(out_dir, f"{codec}_lines.json"), str(args.reps),
                                 os.path.join(out_dir, f"{codec}_engine_ids.i32")], one)
            mine = read_codes(os.path.join(out_dir, f"{codec}_ids.i32"))
            theirs = read_codes(os.path.join(out_dir, f"{codec}_engine_ids.i32"))
            same = mine == theirs and e["ways_agree"]
            same_all = same_all and same
            acttok_s = a[codec]["best_s"]
            engine_s = min(e["warm"]["best_s"], e["off"]["best_s"])
            entry[codec] = {"acttok_chunks_per_s": args.chunks / acttok_s, "acttok": a[codec],
                            "engine": {k: e[k] for k in ("warm", "off")}, "ratio": engine_s / acttok_s,
                            "ratio_warm": e["warm"]["best_s"] / acttok_s,
                            "ratio_cache_off": e["off"]["best_s"] / acttok_s, "identical_output": same,
                            "tokens": sum(len(c) for c in mine)}
            q = entry[codec]
            rows.append((f"BPE encode {length}, {codec}", f"{q['acttok_chunks_per_s']:,.0f} chunks/s",
                         f"{args.chunks / engine_s:,.0f} chunks/s (HF)", q["ratio"], ">= 10x", q["ratio"] >= 10,
                         f"engine cache warm {q['ratio_warm']:.1f}x, off {q['ratio_cache_off']:.1f}x; "
                         f"identical: {same}"))
        results[f"bpe_chunks_{length}"] = entry
    return same_all


def report(args, results, rows):
    print(f"{'measure':28} {'acttok':>22} {'peer':>36} {'ratio':>8} {'target':>9}  met   notes")
    for name, a, p, ratio, target, met, note in rows:
        print(f"{name:28} {a:>22} {p:>36} {ratio:8.2f} {target:>9}  {'yes' if met else 'NO ':4}  {note}")
    if "bpe_train_big" in results:
        b = results["bpe_train_big"]
        print(f"BPE train {b['sequences']:,} x 700: {b['acttok_s']:.1f} s, peak RSS {b['acttok_rss_mib']:,.0f} MiB "
              f"(target <= 24 GiB: {'yes' if b['acttok_rss_mib'] <= 24 * 1024 else 'NO'})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    print("ratios: peer time / acttok time (RSS: acttok / peer); times are CPU seconds of each process")


if __name__ == "__main__":
    main()

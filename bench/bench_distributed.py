# SPDX-License-Identifier: Apache-2.0
"""acttok.distributed against the single process: fit and encode of synthetic FAST chunks (10×7) on a local Ray
cluster of 1 and of 2 worker CPUs, with the single-process acttok.fit / encode_batch beside them.

    python3 bench/bench_distributed.py [--chunks 1000000] [--episodes 1000] [--json out.json]

Chunks are the windows of random-walk episodes (stride 1, H = 10): episodes of chunks/episodes + 9 steps. Reports
seconds, chunks/s, the 2-worker / 1-worker speed-up, and the peak resident memory of the driver (single process)
and of the largest Ray worker (read from /proc after each run)."""
import argparse
import json
import os
import resource
import time

import numpy as np
import ray

import acttok
import acttok.distributed as dist


def episodes_of(chunks, count, seed=0):
    rng = np.random.default_rng(seed)
    steps = chunks // count + 9
    return [np.cumsum(rng.normal(scale=0.02, size=(steps, 7)), axis=0) for _ in range(count)]


@ray.remote
def _worker_peak_kib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def timed(f):
    start = time.perf_counter()
    out = f()
    return out, time.perf_counter() - start


def run_cluster(cpus, episodes, tok, chunks):
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        ds = dist.episodes_dataset(episodes).repartition(4 * cpus).materialize()
        _, fit_s = timed(lambda: dist.fit("fast", ds))
        _, enc_s = timed(lambda: dist.encode(tok, ds).materialize())
        peak = max(ray.get([_worker_peak_kib.remote() for _ in range(4 * cpus)]))
    finally:
        ray.shutdown()
    return {"cpus": cpus, "fit_s": fit_s, "encode_s": enc_s, "encode_chunks_per_s": chunks / enc_s,
            "fit_chunks_per_s": chunks / fit_s, "worker_peak_mib": peak / 1024}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--chunks", type=int, default=1_000_000)
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--json")
    a = p.parse_args()
    episodes = episodes_of(a.chunks, a.episodes)
    chunks = sum(len(e) - 9 for e in episodes)
    tok, fit_s = timed(lambda: acttok.fit("fast", episodes, threads=1))
    windows = [c for e in episodes for c in tok.chunk(e)]
    _, enc_s = timed(lambda: tok.encode_batch(windows, threads=1))
    single = {"fit_s": fit_s, "encode_s": enc_s, "encode_chunks_per_s": chunks / enc_s,
              "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    runs = [run_cluster(c, episodes, tok, chunks) for c in (1, 2)]
    report = {"chunks": chunks, "single_process_1_thread": single, "ray": runs,
              "encode_speedup_2_vs_1": runs[0]["encode_s"] / runs[1]["encode_s"],
              "fit_speedup_2_vs_1": runs[0]["fit_s"] / runs[1]["fit_s"]}
    print(json.dumps(report, indent=2))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=2)


if __name__ == "__main__":
    os.environ.setdefault("RAY_DATA_DISABLE_PROGRESS_BARS", "1")
    main()

# SPDX-License-Identifier: Apache-2.0
"""Fit a FAST tokenizer on a directory of episode files and tokenize it with Ray Data, one ids file per block.

    python3 examples/python/ray_tokenize.py EPISODES_DIR OUT_DIR [--paradigm fast] [--tokenizer FILE]

Each file of EPISODES_DIR is one episode: `.npy` (an (N, D) array) or `.csv` (a header row, then N rows of D
numbers). The fit is acttok.distributed.fit (the file acttok.fit would save on the same episodes); with
--tokenizer an existing tokenizer file is used instead. The episodes are read on the workers. Ray starts a local
cluster on every core; to run on a cluster, set RAY_ADDRESS (or pass --address ray://head:10001), and give an
OUT_DIR that every worker sees."""
import argparse
import os

import numpy as np
import ray
import ray.data

import acttok
import acttok.distributed as dist


def read_episode(row):
    path = row["path"]
    if path.endswith(".npy"):
        actions = np.load(path)
    else:
        actions = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {"index": row["index"], "actions": np.ascontiguousarray(actions, dtype=np.float64)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("episodes")
    p.add_argument("out")
    p.add_argument("--paradigm", default="fast")
    p.add_argument("--tokenizer", help="an acttok tokenizer file to use instead of fitting one")
    p.add_argument("--address", default=os.environ.get("RAY_ADDRESS"), help="a Ray cluster (default: local)")
    a = p.parse_args()

    files = sorted(f for f in os.listdir(a.episodes) if f.endswith((".npy", ".csv")))
    if not files:
        raise SystemExit(f"{a.episodes}: no .npy or .csv episode files")
    ray.init(address=a.address)
    paths = [{"index": i, "path": os.path.abspath(os.path.join(a.episodes, f))} for i, f in enumerate(files)]
    episodes = ray.data.from_items(paths).map(read_episode).materialize()

    tok = acttok.load(a.tokenizer) if a.tokenizer else dist.fit(a.paradigm, episodes)
    os.makedirs(a.out, exist_ok=True)
    tok.save(os.path.join(a.out, "tokenizer.json"))
    written = dist.encode_to_files(tok, episodes, os.path.join(a.out, "ids"))
    print(f"{len(files)} episodes -> {len(written)} ids files in {os.path.join(a.out, 'ids')}; "
          f"vocab_size {tok.vocab_size}")


if __name__ == "__main__":
    main()

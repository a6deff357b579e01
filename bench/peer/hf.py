#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# acttok: the Hugging Face side of the peer comparison (PyPI tokenizers==0.23.2), run by compare.py.
#
#   hf.py train <words.txt> <tokenizer.json>           prints {"train_s", "train_cpu_s", "vocab"}
#   hf.py encode <tokenizer.json> <words.txt> <reps> <pieces.i32>   prints {"best_s", "median_s"} (CPU s)
#
# words.txt: one sequence per line, one character per symbol. Training uses the model's default BpeTrainer
# (vocab_size 30000, min_frequency 0) with a whitespace-split pre-tokenizer, so each line is one word. Encoding uses
# encode_batch; run it with TOKENIZERS_PARALLELISM=false and RAYON_NUM_THREADS=1 for one thread.
# pieces.i32: per sequence its token count, then each token's length in symbols (characters).
#
#   hf.py encode-ids <tokenizer.json> <lines.json> <reps> <ids.i32>
#       encode_batch of the JSON array of strings, two ways, each `reps` times after a garbage collection (outside
#       the timed region): "warm" (the tokenizer as loaded, word cache on: from the second repetition on, it holds
#       the words it saw, up to its capacity, if the engine caches words that long) and "off" (the same model built
#       with cache_capacity 0: every word is merged). Prints per way {"first_s", "best_s", "median_s"} (CPU s) and
#       whether the two outputs agree; ids.i32: per string its token count, then the ids.
import gc
import json
import sys
import time
from array import array

from tokenizers import Tokenizer, pre_tokenizers
from tokenizers.models import BPE


def cpu() -> float:
    """CPU seconds of the process (all threads), the measure that stays meaningful on a shared machine."""
    return time.process_time()


def write_i32(path: str, values) -> None:
    with open(path, "wb") as f:
        array("i", values).tofile(f)


def train(words: str, out: str) -> None:
    t = Tokenizer(BPE())
    t.pre_tokenizer = pre_tokenizers.WhitespaceSplit()
    trainer = t.model.get_trainer()
    trainer.show_progress = False
    t0, c0 = time.perf_counter(), cpu()
    t.train([words], trainer)
    train_s, train_cpu_s = time.perf_counter() - t0, cpu() - c0
    t.save(out, pretty=False)
    print(json.dumps({"train_s": train_s, "train_cpu_s": train_cpu_s, "vocab": t.get_vocab_size()}))


def encode(model: str, words: str, reps: str, out: str) -> None:
    t = Tokenizer.from_file(model)
    with open(words, encoding="utf-8") as f:
        lines = [line for line in f.read().split("\n") if line]
    times, encodings = [], None
    for _ in range(int(reps)):
        c0 = cpu()
        encodings = t.encode_batch(lines, add_special_tokens=False)
        times.append(cpu() - c0)
    length = {i: len(token) for token, i in t.get_vocab().items()}  # outside the timed loop
    pieces = []
    for e in encodings:
        pieces.append(len(e.ids))
        pieces.extend(length[i] for i in e.ids)
    write_i32(out, pieces)
    times.sort()
    print(json.dumps({"best_s": times[0], "median_s": times[len(times) // 2]}))


def encode_ids(model: str, lines_path: str, reps: str, out: str) -> None:
    with open(lines_path, encoding="utf-8") as f:
        lines = json.load(f)
    with open(model, encoding="utf-8") as f:
        saved = json.load(f)["model"]
    merges = [tuple(m.split(" ")) if isinstance(m, str) else tuple(m) for m in saved["merges"]]

    def uncached():
        t = Tokenizer.from_file(model)
        t.model = BPE(saved["vocab"], merges, cache_capacity=0)
        return t

    def run(make):
        t, times, encodings = make(), [], None
        for _ in range(int(reps)):
            encodings = None
            gc.collect()
            c0 = cpu()
            encodings = t.encode_batch(lines, add_special_tokens=False)
            times.append(cpu() - c0)
        first_s = times[0]
        times.sort()
        return {"first_s": first_s, "best_s": times[0], "median_s": times[len(times) // 2]}, [e.ids for e in encodings]

    warm, warm_ids = run(lambda: Tokenizer.from_file(model))
    off, off_ids = run(uncached)
    flat = []
    for ids in off_ids:
        flat.append(len(ids))
        flat.extend(ids)
    write_i32(out, flat)
    print(json.dumps({"warm": warm, "off": off, "ways_agree": warm_ids == off_ids}))


def main() -> None:
    commands = {"train": train, "encode": encode, "encode-ids": encode_ids}
    if len(sys.argv) < 2 or sys.argv[1] not in commands:
        sys.exit("usage: hf.py train|encode|encode-ids ...")
    commands[sys.argv[1]](*sys.argv[2:])


if __name__ == "__main__":
    main()

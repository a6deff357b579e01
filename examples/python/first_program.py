# SPDX-License-Identifier: Apache-2.0
"""acttok from Python: load a Hugging Face FAST tokenizer directory, encode a batch of action chunks, decode it.
Run from the repository root: python3 examples/python/first_program.py [directory]"""
import sys

import numpy as np

import acttok

directory = sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/hf_acttok_small"
tok = acttok.load(directory)  # tokenizer.json + processor_config.json, the files the reference writes

rng = np.random.default_rng(0)
chunks = np.cumsum(rng.normal(scale=0.05, size=(256, 10, 7)), axis=1)  # (B, H, D) normalized actions

ids = tok.encode_batch(chunks)  # list of 256 token lists, the Hugging Face processor's ids
actions = tok.decode_batch(ids, action_dim=7)  # (256, 10, 7) float64; a malformed code raises acttok.DecodeError

print(f"{tok.paradigm}: {sum(map(len, ids)) / len(ids):.1f} tokens per chunk, "
      f"max |error| {np.abs(actions - chunks).max():.3f}")

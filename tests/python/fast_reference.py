# SPDX-License-Identifier: Apache-2.0
"""The reference FAST pipeline users run (physical-intelligence/fast's processor, restated from
fast-reference.md): scipy.fft DCT-II norm="ortho" along time in the input's precision, np.around, chr(x - min_token)
strings, then the Hugging Face `tokenizers` engine (PyPI). The tests and bench/python compare acttok with it."""
from __future__ import annotations

import json
import os

import numpy as np
from scipy.fft import dct, idct
from tokenizers import Tokenizer as EngineTokenizer


class ReferenceFast:
    def __init__(self, engine: EngineTokenizer, scale: float, min_token: int):
        self.engine, self.scale, self.min_token = engine, scale, min_token

    @classmethod
    def from_directory(cls, directory: str) -> "ReferenceFast":
        with open(os.path.join(directory, "processor_config.json"), encoding="utf-8") as f:
            config = json.load(f)
        return cls(EngineTokenizer.from_file(os.path.join(directory, "tokenizer.json")), config["scale"],
                   config["min_token"])

    def strings(self, chunks: np.ndarray) -> list[str]:
        coeff = np.around(dct(chunks, axis=1, norm="ortho") * self.scale)
        return ["".join(map(chr, np.maximum(c.flatten() - self.min_token, 0).astype(int))) for c in coeff]

    def encode(self, chunks: np.ndarray) -> list[list[int]]:
        return [e.ids for e in self.engine.encode_batch(self.strings(chunks))]

    def encode_one_by_one(self, chunks: np.ndarray) -> list[list[int]]:
        """As the reference processor's loop: one engine call per chunk."""
        return [self.engine.encode(s).ids for s in self.strings(chunks)]

    def decode(self, ids: list[list[int]], time_horizon: int, action_dim: int) -> np.ndarray:
        out = []
        for t in ids:
            coeff = np.array(list(map(ord, self.engine.decode(t)))) + self.min_token
            coeff = coeff.reshape(time_horizon, action_dim)
            out.append(idct(coeff / self.scale, axis=0, norm="ortho"))
        return np.stack(out)


def reference_fit(chunks, scale: float = 10, vocab_size: int = 1024) -> tuple[EngineTokenizer, int]:
    """The reference fit(): a ByteLevel BPE trained by the engine on the chunks' strings; returns it and min_token."""
    from tokenizers import ByteLevelBPETokenizer
    from tokenizers.trainers import BpeTrainer

    coeffs = [dct(np.asarray(a), axis=0, norm="ortho").flatten() for a in chunks]
    symbols = np.around(np.concatenate(coeffs) * scale)
    max_token, min_token = int(symbols.max()), int(symbols.min())
    bpe = ByteLevelBPETokenizer()
    trainer = BpeTrainer(vocab_size=vocab_size, min_frequency=2, show_progress=False, special_tokens=[],
                         initial_alphabet=[chr(i) for i in range(max_token - min_token + 1)], max_token_length=10000)

    def strings():
        for c in coeffs:
            yield "".join(map(chr, np.maximum(np.around(c * scale) - min_token, 0).astype(int)))

    bpe._tokenizer.train_from_iterator(strings(), trainer=trainer)
    return bpe._tokenizer, min_token


def write_reference_directory(directory: str, engine: EngineTokenizer, scale: float, vocab_size: int,
                              min_token: int) -> None:
    """tokenizer.json and processor_config.json as the reference processor's save_pretrained writes them."""
    os.makedirs(directory, exist_ok=True)
    engine.save(os.path.join(directory, "tokenizer.json"))
    config = {"action_dim": None, "min_token": min_token, "processor_class": "UniversalActionProcessor",
              "scale": scale, "time_horizon": None, "vocab_size": vocab_size}
    with open(os.path.join(directory, "processor_config.json"), "w", encoding="utf-8") as f:
        json.dump(config, f, indent=2)

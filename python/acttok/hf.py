# SPDX-License-Identifier: Apache-2.0
"""Drop-in replacements for the Hugging Face FAST processor (physical-intelligence/fast), for code that calls it
the way lerobot's ActionTokenizerProcessorStep and openpi's FASTTokenizer do: ``proc(actions)`` and
``proc.decode(ids, time_horizon=..., action_dim=...)``.

    from acttok.hf import UniversalActionProcessor
    proc = UniversalActionProcessor.from_pretrained("path/to/fast_tokenizer")   # was AutoProcessor.from_pretrained
    ids = proc(actions)                       # (B, H, D) -> list of token lists, the reference's ids
    actions = proc.decode(ids)                # (B, H, D) float64; a malformed code raises acttok.DecodeError

The ids are those of the reference processor (the C++ fast_hf). Only ``decode_mode="reference"`` gives the
reference's all-zero chunk for a code of the wrong length; the default raises instead.
"""
from __future__ import annotations

import os

import numpy as np

from . import InvalidInput, Tokenizer, make

__all__ = ["UniversalActionProcessor", "ActionProcessor"]


def _as_numpy(x) -> np.ndarray:
    # torch tensors (and the like) through .numpy(), so torch is never imported here.
    if isinstance(x, np.ndarray):
        return x
    if hasattr(x, "numpy"):
        if hasattr(x, "detach"):
            x = x.detach()
        if hasattr(x, "cpu"):
            x = x.cpu()
        return x.numpy()
    return np.asarray(x)


def _batch(actions, where: str) -> np.ndarray:
    a = _as_numpy(actions)
    if a.ndim == 2:  # one chunk, as the reference's [None]
        a = a[None]
    if a.ndim != 3:
        raise InvalidInput(f"{where}: actions have shape {a.shape}, expected (B, H, D) or (H, D)")
    return a


class ActionProcessor:
    """Any discrete acttok tokenizer behind the Hugging Face processor's call shape:
    ``proc(actions)`` → list of token lists, ``proc.decode(ids, time_horizon=None, action_dim=None)`` → (B, H, D).
    Use it to put Stable-FAST, VQ, binning or B-spline tokens where a FAST processor was."""

    def __init__(self, tokenizer: Tokenizer, *, decode_mode: str = "strict", threads: int = 0):
        if not tokenizer.is_discrete:
            raise InvalidInput(f"ActionProcessor: the {tokenizer.paradigm} tokenizer's codes are real values, "
                               "expected a tokenizer of token ids")
        self.tokenizer = tokenizer
        self._encode_batch = tokenizer.encode_batch
        self.decode_mode = decode_mode
        self.threads = threads
        self.time_horizon = None
        self.action_dim = None
        self.called_time_horizon = None
        self.called_action_dim = None

    @property
    def vocab_size(self) -> int:
        return self.tokenizer.vocab_size

    def __call__(self, action_chunk) -> list[list[int]]:
        # A (B, H, D) NumPy array goes straight to C++ (the one-chunk call's overhead is mostly Python's).
        if type(action_chunk) is not np.ndarray or action_chunk.ndim != 3:
            action_chunk = _batch(action_chunk, f"{type(self).__name__}.__call__")
        shape = action_chunk.shape
        self.called_time_horizon = shape[1]
        self.called_action_dim = shape[2]
        return self._encode_batch(action_chunk, self.threads)

    def decode(self, tokens, *, time_horizon: int | None = None, action_dim: int | None = None) -> np.ndarray:
        # The reference's shape priority, sticky like its attributes: keyword, then earlier value, then the last
        # __call__'s shape (0 counts as unset, as with its `or`).
        self.time_horizon = time_horizon or self.time_horizon or self.called_time_horizon
        self.action_dim = action_dim or self.action_dim or self.called_action_dim
        if hasattr(tokens, "tolist"):
            tokens = tokens.tolist()
        return self.tokenizer.decode_batch(tokens, time_horizon=self.time_horizon, action_dim=self.action_dim,
                                           mode=self.decode_mode, threads=self.threads)


class UniversalActionProcessor(ActionProcessor):
    """The Hugging Face FAST processor's interface over the C++ fast_hf (same ids, same files)."""

    def __init__(self, tokenizer: Tokenizer, *, time_horizon: int | None = None, action_dim: int | None = None,
                 decode_mode: str = "strict", threads: int = 0):
        if tokenizer.paradigm != "fast-hf":
            raise InvalidInput(f"UniversalActionProcessor: the tokenizer is {tokenizer.paradigm}, expected fast-hf "
                               "(use acttok.hf.ActionProcessor for other paradigms)")
        super().__init__(tokenizer, decode_mode=decode_mode, threads=threads)
        self.time_horizon = time_horizon
        self.action_dim = action_dim
        self.scale, self.min_token = tokenizer._hf_config()

    @classmethod
    def from_pretrained(cls, directory, *, decode_mode: str = "strict", threads: int = 0, **_ignored):
        """Loads a Hugging Face FAST directory (tokenizer.json + processor_config.json). Hub names are not
        fetched: download the directory first. Extra keywords (trust_remote_code, ...) are accepted and ignored."""
        directory = os.fspath(directory)
        if not os.path.isdir(directory):
            from . import FormatError
            raise FormatError(f"UniversalActionProcessor.from_pretrained: '{directory}' is not a directory holding "
                              "tokenizer.json and processor_config.json")
        tok = Tokenizer.load(directory)
        config = _read_config(directory)
        return cls(tok, time_horizon=config.get("time_horizon"), action_dim=config.get("action_dim"),
                   decode_mode=decode_mode, threads=threads)

    @classmethod
    def fit(cls, action_data, scale: float = 10, vocab_size: int = 1024, *, time_horizon: int | None = None,
            action_dim: int | None = None, threads: int = 0, decode_mode: str = "strict"):
        """The reference fit(): BPE over the DCT symbols of `action_data`, a list of (T, D) chunks (or a
        (B, T, D) array) of one length T, fitted in C++ (same vocabulary and merges as the reference)."""
        chunks = [_as_numpy(c) for c in action_data] if isinstance(action_data, (list, tuple)) else \
            list(_batch(action_data, "UniversalActionProcessor.fit"))
        if not chunks:
            raise InvalidInput("UniversalActionProcessor.fit: no chunks given")
        lengths = sorted({c.shape[0] for c in chunks if c.ndim == 2})
        if len(lengths) != 1:
            raise InvalidInput(f"UniversalActionProcessor.fit: chunks have lengths {lengths[:5]}, expected one "
                               "common length T")
        tok = make("fast-hf", horizon=int(lengths[0]), scale=float(scale), vocab_size=int(vocab_size))
        tok.fit(chunks, threads=threads)
        return cls(tok, time_horizon=time_horizon, action_dim=action_dim, decode_mode=decode_mode, threads=threads)

    def save_pretrained(self, directory) -> None:
        """Writes tokenizer.json, tokenizer_config.json and processor_config.json (the reference loads them)."""
        self.tokenizer.export_hf(os.fspath(directory))

    def __repr__(self) -> str:
        return (f"acttok.hf.UniversalActionProcessor(vocab_size={self.vocab_size}, scale={self.scale}, "
                f"min_token={self.min_token}, time_horizon={self.time_horizon}, action_dim={self.action_dim})")


def _read_config(directory: str) -> dict:
    import json
    with open(os.path.join(directory, "processor_config.json"), encoding="utf-8") as f:
        return json.load(f)

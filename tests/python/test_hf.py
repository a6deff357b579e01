# SPDX-License-Identifier: Apache-2.0
"""acttok.hf.UniversalActionProcessor against the reference pipeline (scipy DCT, np.around, the Hugging Face
`tokenizers` engine): the same ids on acttok-written and engine-trained tokenizers, the same decoded actions, and
the call shapes of lerobot's ActionTokenizerProcessorStep and openpi's FASTTokenizer."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import acttok
from acttok.hf import ActionProcessor, UniversalActionProcessor
from conftest import FIXTURES, chunks_of, smooth_episodes
from fast_reference import ReferenceFast, reference_fit, write_reference_directory

HF_DIRS = ["hf_acttok_small", "hf_acttok_latin", "hf_acttok_fastplus"]


@pytest.mark.parametrize("name", HF_DIRS)
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_ids_equal_the_engines_on_acttok_written_tokenizers(name, dtype):
    directory = str(FIXTURES / name)
    proc = UniversalActionProcessor.from_pretrained(directory)
    ref = ReferenceFast.from_directory(directory)
    chunks = chunks_of(smooth_episodes(seed=3, count=30, dims=7, amplitude=1.5), 10).astype(dtype)
    assert len(chunks) > 100
    assert proc(chunks) == ref.encode(chunks)


@pytest.fixture(scope="module")
def engine_fitted(tmp_path_factory):
    """A tokenizer fitted by the reference fit() (the engine's BpeTrainer), saved as the reference saves it."""
    chunks = chunks_of(smooth_episodes(seed=11, count=60, dims=4), 10)
    engine, min_token = reference_fit(list(chunks), scale=10, vocab_size=400)
    directory = str(tmp_path_factory.mktemp("engine_fitted"))
    write_reference_directory(directory, engine, 10, 400, min_token)
    return directory, chunks


def test_ids_equal_the_engines_on_a_tokenizer_fitted_by_the_reference(engine_fitted):
    directory, train = engine_fitted
    proc = UniversalActionProcessor.from_pretrained(directory)
    ref = ReferenceFast.from_directory(directory)
    unseen = chunks_of(smooth_episodes(seed=12, count=40, dims=4, amplitude=1.3), 10)
    assert proc(train) == ref.encode(train)
    assert proc(unseen) == ref.encode(unseen)
    assert proc.tokenizer.encode_batch(unseen) == ref.encode_one_by_one(unseen)


def test_fit_gives_the_reference_fits_vocabulary_and_merges(engine_fitted, tmp_path):
    directory, train = engine_fitted
    ours = UniversalActionProcessor.fit(list(train), scale=10, vocab_size=400)
    ours.save_pretrained(tmp_path)
    with open(f"{directory}/tokenizer.json", encoding="utf-8") as f:
        theirs = json.load(f)["model"]
    with open(tmp_path / "tokenizer.json", encoding="utf-8") as f:
        mine = json.load(f)["model"]
    assert mine["vocab"] == theirs["vocab"]
    assert [tuple(m.split(" ")) if isinstance(m, str) else tuple(m) for m in mine["merges"]] == \
           [tuple(m.split(" ")) if isinstance(m, str) else tuple(m) for m in theirs["merges"]]
    assert ours.min_token == json.load(open(f"{directory}/processor_config.json"))["min_token"]
    # and the saved directory loads into the engine with the same ids
    ref = ReferenceFast.from_directory(str(tmp_path))
    assert ours(train) == ref.encode(train)


@settings(max_examples=60, deadline=None, database=None)  # nothing written into the source tree
@given(seed=st.integers(0, 2**32 - 1), dims=st.integers(1, 9), horizon=st.integers(1, 24),
       amplitude=st.floats(0.01, 3.0), f32=st.booleans())
def test_any_chunk_gives_the_engines_ids(seed, dims, horizon, amplitude, f32):
    directory = str(FIXTURES / "hf_acttok_small")
    proc, ref = _small()
    rng = np.random.default_rng(seed)
    chunks = rng.normal(scale=amplitude, size=(3, horizon, dims)).cumsum(axis=1) * 0.2
    if f32:
        chunks = chunks.astype(np.float32)
    assert proc(chunks) == ref.encode(chunks), directory


_cache = {}


def _small():
    if not _cache:
        directory = str(FIXTURES / "hf_acttok_small")
        _cache["v"] = (UniversalActionProcessor.from_pretrained(directory), ReferenceFast.from_directory(directory))
    return _cache["v"]


def test_decode_equals_the_reference_decode():
    proc, ref = _small()
    chunks = chunks_of(smooth_episodes(seed=5, count=20, dims=7), 10)
    ids = proc(chunks)
    ours = proc.decode(ids)
    assert ours.shape == chunks.shape and ours.dtype == np.float64
    # The same coefficients; scipy's inverse DCT (an FFT) and acttok's (a cached basis) round differently.
    np.testing.assert_allclose(ours, ref.decode(ids, 10, 7), rtol=0, atol=1e-13)
    assert np.abs(ours - chunks).max() < 0.1  # γ = 10: rounding error only


def test_decode_shape_priority_is_the_references():
    proc = UniversalActionProcessor.from_pretrained(FIXTURES / "hf_acttok_small")
    chunks = chunks_of(smooth_episodes(seed=5, count=4, dims=7), 10)
    ids = proc(chunks)
    assert (proc.called_time_horizon, proc.called_action_dim) == (10, 7)
    assert proc.decode(ids).shape == chunks.shape  # the last call's shape
    with pytest.raises(acttok.DecodeError, match="coefficient rows"):
        proc.decode(ids, time_horizon=5)  # keyword wins, and sticks
    assert proc.time_horizon == 5


def test_a_malformed_code_raises_unless_the_reference_mode_is_asked_for():
    proc = UniversalActionProcessor.from_pretrained(FIXTURES / "hf_acttok_small")
    chunk = chunks_of(smooth_episodes(seed=2, count=2, dims=7), 10)[:1]
    ids = proc(chunk)[0]
    with pytest.raises(acttok.DecodeError, match=r"decodes to \d+ symbols, expected a positive multiple of D = 7"):
        proc.decode([ids[:-1]])
    zero = UniversalActionProcessor.from_pretrained(FIXTURES / "hf_acttok_small", decode_mode="reference")
    zero(chunk)
    out = zero.decode([ids[:-1], ids])
    np.testing.assert_array_equal(out[0], np.zeros((10, 7)))
    np.testing.assert_array_equal(out[1], proc.decode([ids])[0])


class FakeTensor:
    """Stands for a torch CPU tensor: .detach(), .cpu(), .numpy(), slicing, no __array__ needed."""

    def __init__(self, a):
        self.a = a

    def detach(self):
        return self

    def cpu(self):
        return self

    def numpy(self):
        return self.a

    def __getitem__(self, key):
        return FakeTensor(self.a[key])

    @property
    def shape(self):
        return self.a.shape


def test_lerobot_style_call():
    # ActionTokenizerProcessorStep._tokenize_action: tokens = self.action_tokenizer(action[i : i + 1].cpu()), one
    # sample per call, then torch.tensor(tokens).flatten().
    proc, ref = _small()
    actions = FakeTensor(chunks_of(smooth_episodes(seed=8, count=6, dims=7), 10).astype(np.float32))
    for i in range(actions.shape[0]):
        tokens = proc(actions[i:i + 1].cpu())
        assert isinstance(tokens, list) and len(tokens) == 1
        assert tokens == ref.encode(actions.a[i:i + 1])
        assert np.array(tokens).flatten().tolist() == tokens[0]


def test_openpi_style_call():
    # openpi FASTTokenizer: self._fast_tokenizer(actions[None])[0] to tokenize, and
    # self._fast_tokenizer.decode([tokens.tolist()], time_horizon=H, action_dim=D)[0] to extract actions.
    proc = UniversalActionProcessor.from_pretrained(FIXTURES / "hf_acttok_small")
    actions = chunks_of(smooth_episodes(seed=9, count=2, dims=7), 10)[0]
    tokens = np.array(proc(actions[None])[0])
    fresh = UniversalActionProcessor.from_pretrained(FIXTURES / "hf_acttok_small")
    decoded = fresh.decode([tokens.tolist()], time_horizon=10, action_dim=7)[0]
    assert decoded.shape == (10, 7)
    assert np.abs(decoded - actions).max() < 0.1


def test_action_processor_puts_other_paradigms_behind_the_same_calls(episodes):
    tok = acttok.fit("binning", episodes, horizon=4)
    proc = ActionProcessor(tok)
    chunks = chunks_of(episodes, 4)[:8]
    ids = proc(chunks)
    assert ids == tok.encode_batch(chunks)
    np.testing.assert_array_equal(proc.decode(ids), tok.decode_batch(ids))
    with pytest.raises(acttok.InvalidInput, match="fourier-flow tokenizer's codes are real values"):
        ActionProcessor(acttok.fit("fourier-flow", episodes, horizon=4))


def test_save_pretrained_round_trips(tmp_path):
    proc, ref = _small()
    proc.save_pretrained(tmp_path)
    again = UniversalActionProcessor.from_pretrained(tmp_path)
    chunks = chunks_of(smooth_episodes(seed=4, count=10, dims=7), 10)
    assert again(chunks) == proc(chunks) == ReferenceFast.from_directory(str(tmp_path)).encode(chunks)


def test_from_pretrained_of_a_missing_directory_names_it(tmp_path):
    with pytest.raises(acttok.FormatError, match="is not a directory holding tokenizer.json"):
        UniversalActionProcessor.from_pretrained(tmp_path / "absent")

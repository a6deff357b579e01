# SPDX-License-Identifier: Apache-2.0
"""Batch forms against the single forms, the padded form, in-place reads of arrays, pickling, and use from several
Python threads at once."""
from __future__ import annotations

import copy
import pickle
import threading

import numpy as np
import pytest

import acttok
from conftest import chunks_of

PARADIGMS = ["fast", "stable-fast", "token-targeted", "vq", "binning", "fourier-flow", "bspline", "fast-hf"]


@pytest.fixture(scope="module")
def fitted(episodes):
    bpe = {"fast", "stable-fast", "token-targeted", "fast-hf"}
    return {p: acttok.fit(p, episodes, horizon=6, **({"vocab_size": 300} if p in bpe else {})) for p in PARADIGMS}


@pytest.mark.parametrize("paradigm", PARADIGMS)
def test_batch_equals_single_and_pickle_round_trips(fitted, episodes, paradigm):
    tok = fitted[paradigm]
    chunks = chunks_of(episodes, 6)[:40]
    single = [tok.encode(c) for c in chunks]
    batch = tok.encode_batch(chunks)
    as_list = tok.encode_batch(list(chunks))
    same = (lambda a, b: a == b) if tok.is_discrete else (lambda a, b: all(np.array_equal(x, y) for x, y in zip(a, b)))
    assert same(single, batch) and same(batch, as_list)
    decoded = tok.decode_batch(batch)
    for i, c in enumerate(batch):
        np.testing.assert_array_equal(decoded[i], tok.decode(c))

    again = pickle.loads(pickle.dumps(tok))
    assert again.paradigm == paradigm and again.to_json() == tok.to_json()
    assert same(again.encode_batch(chunks), batch)
    assert copy.deepcopy(tok).to_json() == tok.to_json()


def test_padded_form_round_trips(fitted, episodes):
    tok = fitted["stable-fast"]
    chunks = chunks_of(episodes, 6)[:30]
    ids, lengths = tok.encode_padded(chunks, pad_id=-1)
    codes = tok.encode_batch(chunks)
    assert ids.dtype == np.int32 and ids.shape == (30, max(map(len, codes)))
    assert lengths.tolist() == [len(c) for c in codes]
    for row, n, c in zip(ids, lengths, codes):
        assert row[:n].tolist() == c and (row[n:] == -1).all()
    np.testing.assert_array_equal(tok.decode_padded(ids, lengths, time_horizon=6), tok.decode_batch(codes, time_horizon=6))


def test_strided_float32_and_float64_inputs_agree(fitted, episodes):
    tok = fitted["fast"]
    chunks = chunks_of(episodes, 6)[:10]
    wide = np.zeros((10, 6, 6))
    wide[:, :, ::2] = chunks  # every other column: not contiguous, read through a copy
    assert tok.encode_batch(wide[:, :, ::2]) == tok.encode_batch(chunks)
    fortran = [np.asfortranarray(c) for c in chunks]
    assert tok.encode_batch(fortran) == tok.encode_batch(chunks)
    f32 = chunks.astype(np.float32)
    assert tok.encode_batch(f32) == tok.encode_batch(f32.astype(np.float64))  # widened exactly


def test_stable_fast_windows_and_chunks(fitted, episodes):
    tok = fitted["stable-fast"]
    windows = tok.windows(episodes[0])
    assert windows and all(isinstance(s, int) and isinstance(n, int) and n >= 1 for s, n in windows)
    assert len({n for _, n in windows}) > 1  # variable lengths
    chunks = tok.chunk(episodes[0])
    assert [c.shape[0] for c in chunks] == [n for _, n in windows]


@pytest.mark.parametrize("paradigm", ["fast", "stable-fast", "token-targeted"])
def test_tiles_cut_the_episode_one_chunk_after_another(fitted, episodes, paradigm):
    tok = fitted[paradigm]
    episode = episodes[0]
    tiles = tok.tiles(episode)
    starts = [s for s, _ in tiles]
    assert starts[0] == 0 and all(b == a + n for (a, n), b in zip(tiles, starts[1:]))  # consecutive
    assert tiles[-1][0] < len(episode) <= tiles[-1][0] + tiles[-1][1]  # the last one reaches the end
    if paradigm == "fast":
        assert {n for _, n in tiles} == {6}
    else:
        assert len({n for _, n in tiles}) > 1  # each tile's own variable length
    assert tok.tiles(episode.tolist()) == tiles  # nested lists are read through numpy.asarray
    with pytest.raises(acttok.InvalidInput, match=r"Tokenizer.tiles: the array has shape \(4, 3, 2\) \(3-D\), expected a 2-D"):
        tok.tiles(np.zeros((4, 3, 2)))  # one episode, not a batch


def test_several_python_threads(fitted, episodes):
    tok = fitted["fast-hf"]
    chunks = np.concatenate([chunks_of(episodes, 6)] * 4)
    expected = tok.encode_batch(chunks, threads=1)
    expected_actions = tok.decode_batch(expected, threads=1)
    failures = []

    def work():
        for _ in range(5):
            if tok.encode_batch(chunks, threads=2) != expected:
                failures.append("encode")
            if not np.array_equal(tok.decode_batch(expected, threads=2), expected_actions):
                failures.append("decode")
            if [tok.encode(c) for c in chunks[:5]] != expected[:5]:
                failures.append("single")

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert failures == []

# SPDX-License-Identifier: Apache-2.0
"""Bad input raises the documented acttok exception, with the C++ message (what, where, the value, the range)."""
from __future__ import annotations

import numpy as np
import pytest

import acttok
from conftest import FIXTURES, chunks_of


@pytest.fixture(scope="module")
def fast(episodes):
    return acttok.fit("fast", episodes, horizon=6, vocab_size=300)


def test_the_exception_hierarchy():
    for e in (acttok.InvalidInput, acttok.DecodeError, acttok.FormatError):
        assert issubclass(e, acttok.Error)
    assert issubclass(acttok.InvalidInput, ValueError) and issubclass(acttok.DecodeError, ValueError)
    assert issubclass(acttok.Error, RuntimeError)


def test_wrong_dtype(fast):
    with pytest.raises(acttok.InvalidInput, match=r"Tokenizer.encode: the array's dtype is int64, expected float64 "
                                                  r"or float32"):
        fast.encode(np.zeros((6, 3), dtype=np.int64))
    with pytest.raises(acttok.InvalidInput, match=r"chunk 1: the array's dtype is complex128"):
        fast.encode_batch([np.zeros((6, 3)), np.zeros((6, 3), dtype=complex)])


def test_wrong_rank(fast):
    with pytest.raises(acttok.InvalidInput, match=r"the array has shape \(18,\) \(1-D\), expected a 2-D array"):
        fast.encode(np.zeros(18))
    with pytest.raises(acttok.InvalidInput, match=r"shape \(6, 3\) \(2-D\), expected a 3-D array \(B, H, D\)"):
        fast.encode_batch(np.zeros((6, 3)))


def test_wrong_dims_and_non_finite_values_are_the_libraries_errors(fast, episodes):
    with pytest.raises(acttok.InvalidInput, match=r"4 columns|D = 4|dimension"):
        fast.encode(np.zeros((6, 4)))
    chunk = chunks_of(episodes, 6)[0].copy()
    chunk[2, 1] = np.nan
    with pytest.raises(acttok.InvalidInput, match=r"non-finite|nan"):
        fast.encode(chunk)
    batch = chunks_of(episodes, 6)[:5].copy()
    batch[3, 0, 0] = np.inf
    with pytest.raises(acttok.InvalidInput, match=r"encode_batch: chunk 3: .*(non-finite|inf)"):
        fast.encode_batch(batch)


def test_not_an_array(fast):
    with pytest.raises(acttok.InvalidInput, match=r"expected a NumPy array of float32 or float64 values, got a dict"):
        fast.encode({"a": 1})


def test_bad_codes(fast):
    with pytest.raises(acttok.DecodeError, match=r"bpe::decode: token 99999 at position 1 is outside the vocabulary \[0, 300\)"):
        fast.decode([1, 99999])
    with pytest.raises(acttok.DecodeError, match=r"token id 5000000000 at position 0 is outside the int32 range"):
        fast.decode([5_000_000_000])
    with pytest.raises(acttok.DecodeError, match=r"the item at position 1 is a str, expected an integer token id"):
        fast.decode([1, "2"])
    with pytest.raises(acttok.DecodeError, match=r"decode_batch: code 1: "):
        fast.decode_batch([fast.encode(np.zeros((6, 3))), [-3]])
    value, reason = fast.try_decode([-3])
    assert value is None and "-3" in reason
    results = fast.try_decode_batch([[-3], fast.encode(np.zeros((6, 3)))])
    assert results[0][0] is None and "-3" in results[0][1]
    assert results[1][1] is None and results[1][0].shape == (6, 3)


def test_bad_decode_options(fast):
    with pytest.raises(acttok.InvalidInput, match=r"decode: mode 'lenient' is unknown, expected strict, reference "
                                                  r"or relaxed"):
        fast.decode([1], mode="lenient")
    with pytest.raises(acttok.InvalidInput, match=r"decode: time_horizon is 0, expected >= 1"):
        fast.decode([1], time_horizon=0)


def test_missing_and_damaged_files(tmp_path):
    with pytest.raises(acttok.FormatError, match=r"cannot open '.*absent.json'"):
        acttok.load(tmp_path / "absent.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(acttok.FormatError, match=r"bad.json"):
        acttok.load(bad)
    with pytest.raises(acttok.FormatError, match=r"tokenizer.json|processor_config.json"):
        acttok.load(tmp_path)  # a directory without the Hugging Face files


def test_unknown_paradigm_and_option(episodes):
    with pytest.raises(acttok.InvalidInput, match=r"unknown paradigm 'fastest', expected one of fast, stable-fast"):
        acttok.fit("fastest", episodes)
    with pytest.raises(acttok.InvalidInput, match=r"fast has no option 'horizn'; its options are horizon, stride"):
        acttok.fit("fast", episodes, horizn=5)


def test_unfitted_tokenizer():
    with pytest.raises(acttok.Error, match=r"not fitted"):
        acttok.make("fast").encode(np.zeros((10, 2)))


def test_hf_directory_loads_as_fast_hf():
    tok = acttok.load(FIXTURES / "hf_acttok_small")
    assert tok.paradigm == "fast-hf" and tok.vocab_size > 0 and tok.dims == 0


def test_every_paradigm_takes_its_own_options(episodes):
    vq = acttok.fit("vq", episodes, horizon=4, layers=2, codes=16)
    assert vq.vocab_size == 2 * 16  # one id range per layer
    assert len(vq.encode(chunks_of(episodes, 4)[0])) == 2
    bins = acttok.fit("binning", episodes, horizon=2, bins=64)
    assert bins.vocab_size == 64
    assert acttok.fit("fourier-flow", episodes, horizon=8, keep=3).encode(chunks_of(episodes, 8)[0]).shape == (9,)
    with pytest.raises(acttok.InvalidInput, match=r"fast has no option 'layers'; its options are "
                                                  r"horizon, stride, scale, vocab_size, min_frequency"):
        acttok.make("fast", layers=3)
    with pytest.raises(acttok.InvalidInput, match=r"option 'codes' is 2.5, expected an integer"):
        acttok.make("vq", codes=2.5)
    with pytest.raises(acttok.InvalidInput, match=r"option 'min_frequency' is -1, expected an integer in \[0, 18446744073709551615\]"):
        acttok.make("fast", min_frequency=-1)

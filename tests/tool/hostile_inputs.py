#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Runs every acttok command on hostile inputs under a 4 GiB address-space cap and a time cap, generating the inputs
here (nothing big is committed): JSON nested 100,000 deep on stdin, in a tokenizer file and in tokenizer.json; a code
of 100,000 ids; numbers beyond double's and int64's range; dims, horizons and ids of 1e9 or 2^31 - 1 in files whose
checksum is fixed up; /dev/zero and a 2 GiB sparse file as tokenizer, dataset and stdin. Each must exit 1 (bad data)
or 2 (usage) with one line on stderr matching its expected message, within the time cap.

usage: hostile_inputs.py <acttok executable> <tool_small.csv> <work directory>
"""
import json
import os
import re
import shutil
import subprocess
import sys
import time

MEMORY_KIB = 4 * 1024 * 1024  # ulimit -v 4194304
SECONDS = 5


def fnv1a64(data: bytes) -> str:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return "fnv1a64:%016x" % h


def nlohmann_dump(value) -> str:
    """The compact text nlohmann's dump() writes for the values acttok files hold (keys sorted, integers as is)."""
    return json.dumps(value, separators=(",", ":"), sort_keys=True, ensure_ascii=False)


def resign(path_in, path_out, edit):
    """Applies `edit` to a tokenizer file's content and recomputes its checksum (what an attacker can do)."""
    with open(path_in) as f:
        root = json.load(f)
    if fnv1a64(nlohmann_dump(root["tokenizer"]).encode()) != root["checksum"]:
        sys.exit("hostile_inputs: cannot reproduce the checksum of " + path_in + " (float formatting differs)")
    edit(root["tokenizer"])
    root["checksum"] = fnv1a64(nlohmann_dump(root["tokenizer"]).encode())
    with open(path_out, "w") as f:
        json.dump(root, f)


def run(tool, args, stdin=None):
    # The shell applies the caps to the tool alone; `timeout` kills it if it runs past the time cap.
    command = "ulimit -v %d && exec timeout %d \"$0\" \"$@\"" % (MEMORY_KIB, SECONDS)
    start = time.monotonic()
    with open(stdin, "rb") if stdin else open(os.devnull, "rb") as source:
        p = subprocess.run(["bash", "-c", command, tool] + args, stdin=source, capture_output=True)
    return p.returncode, p.stdout, p.stderr.decode(errors="replace"), time.monotonic() - start


def main():
    tool, csv, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    w = lambda name: os.path.join(work, name)

    def setup(args):
        rc, out, err, _ = run(tool, args)
        if rc != 0:
            sys.exit("hostile_inputs: setup failed: acttok %s\n%s" % (" ".join(args), err))

    setup(["fit", "--paradigm", "fast", "--data", csv, "--horizon", "10", "--vocab-size", "128", "--out", w("fast.json")])
    setup(["fit", "--paradigm", "fast-hf", "--data", csv, "--vocab-size", "128", "--out", w("hf.json")])
    setup(["export-hf", "--tokenizer", w("hf.json"), "--out", w("hf_dir")])

    deep = "[" * 100000 + "]" * 100000
    with open(w("deep.jsonl"), "w") as f:
        f.write("[" + deep + "]\n")
    with open(w("long.jsonl"), "w") as f:
        f.write("[" + ",".join(["5"] * 100000) + "]\n")
    with open(w("huge_number.jsonl"), "w") as f:
        f.write("\n[1e400]\n")
    with open(w("id_2_63.jsonl"), "w") as f:
        f.write("[9223372036854775808]\n")
    with open(w("deep_tokenizer.json"), "w") as f:
        f.write('{"format": "acttok", "tokenizer": ' + deep + "}")
    resign(w("fast.json"), w("dims_1e9.json"), lambda t: t.update(dims=1000000000))
    resign(w("fast.json"), w("horizon_1e9.json"), lambda t: t["chunker"].update(horizon=1000000000))
    resign(w("hf.json"), w("hf_negative_vocab.json"), lambda t: t["codec"]["options"].update(vocab_size=-5))
    with open(w("sparse.json"), "wb") as f:
        f.truncate(2 << 30)
    with open(w("sparse.csv"), "wb") as f:
        f.truncate(2 << 30)

    def hf_dir(name, edit_tokenizer=None, edit_config=None):
        d = w(name)
        shutil.copytree(w("hf_dir"), d)
        if edit_tokenizer:
            with open(os.path.join(d, "tokenizer.json")) as f:
                text = f.read()
            with open(os.path.join(d, "tokenizer.json"), "w") as f:
                f.write(edit_tokenizer(text))
        if edit_config:
            with open(os.path.join(d, "processor_config.json")) as f:
                config = json.load(f)
            edit_config(config)
            with open(os.path.join(d, "processor_config.json"), "w") as f:
                json.dump(config, f)
        return d

    def vocab_id(value):
        def edit(text):
            j = json.loads(text)
            j["model"]["vocab"][next(iter(j["model"]["vocab"]))] = value
            return json.dumps(j)
        return edit

    hf_deep = hf_dir("hf_deep", edit_tokenizer=lambda text: '{"model": ' + deep + "}")
    hf_big_id = hf_dir("hf_big_id", edit_tokenizer=vocab_id(2147483647))
    hf_5e7 = hf_dir("hf_5e7", edit_tokenizer=vocab_id(50000000))
    hf_horizon = hf_dir("hf_horizon", edit_config=lambda c: c.update(time_horizon=1000000000))

    limit_depth = r"JSON nesting depth 100001 is more than the limit of 256 \(acttok::limits::json_depth\)"
    cases = [
        # (name, args, stdin, exit code, stderr regex)
        ("decode_deep_line", ["decode", "--tokenizer", w("fast.json")], w("deep.jsonl"), 1,
         r"^acttok: error: decode: stdin line 1: " + limit_depth),
        ("decode_long_code", ["decode", "--tokenizer", w("fast.json")], w("long.jsonl"), 1,
         r"^acttok: error: decode: stdin line 1: tokenizer::decode: the code has 100000 values, more than the limit "
         r"of 12288 \(acttok::limits::chunk_length 4096 rows × D = 3\)"),
        ("decode_1e400", ["decode", "--tokenizer", w("fast.json")], w("huge_number.jsonl"), 1,
         r"^acttok: error: decode: stdin line 2: not valid JSON \(.*number overflow parsing '1e400'\)"),
        ("decode_id_2_63", ["decode", "--tokenizer", w("fast.json")], w("id_2_63.jsonl"), 1,
         r"^acttok: error: decode: stdin line 1: element 0 is 9223372036854775808, outside the 32-bit token id range"),
        ("decode_dev_zero", ["decode", "--tokenizer", w("fast.json")], "/dev/zero", 1,
         r"^acttok: error: decode: stdin line 1: longer than the limit of 16777216 bytes "
         r"\(acttok::limits::line_bytes\)"),
        ("decode_dims_0", ["decode", "--tokenizer", w("fast.json"), "--dims", "0"], None, 2,
         r"^acttok: --dims: Value 0 not in range 1 to 1024 \(see acttok --help\)"),
        ("decode_dims_1e9", ["decode", "--tokenizer", w("fast.json"), "--dims", "1000000000"], None, 2,
         r"^acttok: --dims: Value 1000000000 not in range 1 to 1024"),
        ("decode_horizon_20000", ["decode", "--tokenizer", w("fast.json"), "--horizon", "20000"], None, 2,
         r"^acttok: --horizon: Value 20000 not in range 1 to 4096"),
        ("encode_horizon_20000", ["encode", "--tokenizer", w("fast.json"), "--data", csv, "--horizon", "20000"], None,
         2, r"^acttok: --horizon: Value 20000 not in range 1 to 4096"),
        ("fit_scale_0", ["fit", "--paradigm", "fast", "--scale", "0", "--out", w("never.json")], None, 2,
         r"^acttok: --scale: Value 0 is not a finite number > 0 \(see acttok --help\)"),
        ("load_deep", ["decode", "--tokenizer", w("deep_tokenizer.json")], None, 1,
         r"^acttok: error: any_tokenizer::load: '.*deep_tokenizer.json': " + limit_depth),
        ("load_dims_1e9", ["decode", "--tokenizer", w("dims_1e9.json")], None, 1,
         r"^acttok: error: tokenizer::load: field 'dims' is 1000000000, more than the limit of 1024 "
         r"\(acttok::limits::dims\) \[file '.*dims_1e9.json'\]"),
        ("load_horizon_1e9", ["decode", "--tokenizer", w("horizon_1e9.json")], None, 1,
         r"^acttok: error: tokenizer::load: the chunker's longest chunk is 1000000000, more than the limit of 4096"),
        ("load_negative_vocab", ["decode", "--tokenizer", w("hf_negative_vocab.json")], None, 1,
         r"^acttok: error: hf_bpe::from_json: options: field 'vocab_size' is -5, expected >= 1"),
        ("load_dev_zero", ["decode", "--tokenizer", "/dev/zero"], None, 1,
         r"^acttok: error: any_tokenizer::load: '/dev/zero' holds more than the limit of 67108864 bytes "
         r"\(acttok::limits::json_bytes\)"),
        ("load_sparse", ["encode", "--tokenizer", w("sparse.json"), "--data", csv], None, 1,
         r"^acttok: error: any_tokenizer::load: '.*sparse.json' has 2147483648 bytes, more than the limit of "
         r"67108864 \(acttok::limits::json_bytes\)"),
        ("import_hf_deep", ["import-hf", hf_deep, "--out", w("never.json")], None, 1,
         r"^acttok: error: tokenizer.json: " + limit_depth),
        ("import_hf_id_2_31", ["import-hf", hf_big_id, "--out", w("never.json")], None, 1,
         r"^acttok: error: tokenizer.json.model.vocab\['.*'\] is 2147483647, more than the largest id 1048575 "
         r"allowed \(acttok::limits::vocab_size\)"),
        ("import_hf_id_5e7", ["import-hf", hf_5e7, "--out", w("never.json")], None, 1,
         r"is 50000000, more than the largest id 1048575 allowed"),
        ("import_hf_horizon", ["import-hf", hf_horizon, "--out", w("never.json")], None, 1,
         r"^acttok: error: import_hf: .*processor_config.json: field 'time_horizon' is 1000000000, more than the "
         r"limit of 4096"),
        ("fit_csv_sparse", ["fit", "--paradigm", "fast", "--data", w("sparse.csv"), "--out", w("never.json")], None,
         1, r"^acttok: error: acttok::read_dataset: .*sparse.csv: has 2147483648 bytes, more than the limit of "
            r"1073741824 \(acttok::limits::file_bytes\)"),
        ("compare_csv_sparse", ["compare", "--data", w("sparse.csv")], None, 1,
         r"^acttok: error: acttok::read_dataset: .*sparse.csv: has 2147483648 bytes"),
        ("stats_csv_sparse", ["stats", "--data", w("sparse.csv")], None, 1,
         r"^acttok: error: acttok::read_dataset: .*sparse.csv: has 2147483648 bytes"),
    ]
    # /dev/zero has no .csv extension: give the CSV reader an endless file through a symbolic link.
    os.symlink("/dev/zero", w("zero.csv"))
    cases.append(("stats_csv_dev_zero", ["stats", "--data", w("zero.csv")], None, 1,
                  r"^acttok: error: acttok::read_csv: .*zero.csv:1: the line is longer than the limit of 16777216 "
                  r"bytes \(acttok::limits::line_bytes\)"))
    cases.append(("encode_csv_dev_zero", ["encode", "--tokenizer", w("fast.json"), "--data", w("zero.csv")], None, 1,
                  r"^acttok: error: acttok::read_csv: .*zero.csv:1: the line is longer than the limit"))

    failures = []
    for name, args, stdin, want_rc, pattern in cases:
        rc, _, err, seconds = run(tool, args, stdin)
        lines = err.splitlines()
        problems = []
        if rc == 124:
            problems.append("timed out after %d s" % SECONDS)
        elif rc != want_rc:
            problems.append("exit code %d, expected %d" % (rc, want_rc))
        if len(lines) != 1:
            problems.append("%d lines on stderr, expected 1" % len(lines))
        if not re.search(pattern, err):
            problems.append("stderr does not match %r" % pattern)
        print("%-24s exit %3d in %5.2f s  %s" % (name, rc, seconds, "ok" if not problems else "; ".join(problems)))
        if problems:
            failures.append("%s: %s\n  command: acttok %s\n  stderr: %s" % (name, "; ".join(problems),
                                                                            " ".join(args), err[:2000]))
    if failures:
        sys.exit("hostile_inputs: %d of %d cases failed\n%s" % (len(failures), len(cases), "\n".join(failures)))
    print("hostile_inputs: all %d cases exit cleanly within %d s under a %d KiB address-space cap" %
          (len(cases), SECONDS, MEMORY_KIB))


if __name__ == "__main__":
    main()

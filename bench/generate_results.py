#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Builds and runs acttok's Google Benchmark suite and the peer comparison, and writes docs/performance.md.

    bench/generate_results.py                 # full run: --benchmark_min_time=0.5, 3 repetitions (medians)
    bench/generate_results.py --quick         # one repetition of --benchmark_min_time=0.05 per case
    bench/generate_results.py --no-peer       # the Google Benchmark suite only

The file records the date, the machine (CPU model, cores, compiler, flags), every command and every figure of this
one run; running the script again replaces it. The shared datasets are found through --data-dir, then the
environment variable ACTTOK_DATA_DIR, then CMake's default (../shared/data beside the source tree); benchmarks on a
dataset that is absent are skipped by the suite itself.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Rate counters the suite reports, in the order a table shows them.
RATE_COUNTERS = ["chunks/s", "values/s", "symbols/s", "steps/s", "vectors/s"]


# The summary at the top of the file (and quoted by the README): (what, executable, case, counter or "cpu_time").
SUMMARY = [
    ("DCT-II of a 50×14 double chunk, batched", "acttok_bench_dct", "BM_DctForwardBatch<double>/H:50/D:14", "chunks/s"),
    ("FAST encode of a 10×7 chunk (BPE 1024)", "acttok_bench_paradigms", "BM_Encode<fast_case>", "chunks/s"),
    ("FAST decode of the same codes", "acttok_bench_paradigms", "BM_Decode<fast_case>", "chunks/s"),
    ("BPE encode of a 350-symbol chunk, native", "acttok_bench_bpe", "BM_BpeEncodeNative/350", "chunks/s"),
    ("BPE encode of a 350-symbol chunk, Hugging Face compatible", "acttok_bench_bpe", "BM_BpeEncodeHf/350",
     "chunks/s"),
    ("BPE training on 20,000 × 700 symbols, vocabulary 30,000", "acttok_bench_bpe",
     "BM_BpeTrainVocab30k/20000/iterations:1", "cpu_time"),
    ("Stable-FAST chunking of robosuite_panda_osc at level 2", "acttok_bench_chunking", "BM_ChunkFast/2/2",
     "chunks/s"),
    ("… the literal algorithm on the same episodes", "acttok_bench_chunking", "BM_ChunkLiteral/2/2", "chunks/s"),
]


def summary_table(results: dict[str, dict], build: Path, mode: list[str]) -> list[str]:
    lines = ["| what | figure | command |", "|---|---:|---|"]
    for what, bench, case, measure in SUMMARY:
        rows = [b for b in results.get(bench, {}).get("benchmarks", [])
                if b["run_name"] == case and (b.get("run_type") == "iteration" or b.get("aggregate_name") == "median")]
        if not rows or rows[0].get("error_occurred") or (measure != "cpu_time" and measure not in rows[0]):
            figure = "not measured"
        elif measure == "cpu_time":
            figure = time_text(rows[0]["cpu_time"], rows[0]["time_unit"]) + " CPU"
        else:
            figure = f"{si(rows[0][measure])} {measure}"
        cmd = shown([str(build / "bench" / bench), *mode, f"--benchmark_filter=^{case}$"])
        lines.append(f"| {what} | {figure} | `{cmd}` |")
    return lines


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    print("+", " ".join(shlex.quote(c) for c in cmd), file=sys.stderr, flush=True)
    return subprocess.run(cmd, check=True, text=True, **kw)


def shown(cmd: list[str]) -> str:
    """A command as the reader types it from the source tree (paths inside it made relative)."""
    out = []
    for c in cmd:
        p = Path(c)
        if p.is_absolute():
            try:
                c = str(p.relative_to(ROOT))
            except ValueError:
                pass
        out.append(c if "$ACTTOK" in c else shlex.quote(c) if c else "''")
    return " ".join(out)


def cmake_cache(build: Path) -> dict[str, str]:
    cache = {}
    for line in (build / "CMakeCache.txt").read_text().splitlines():
        if line and not line.startswith(("#", "//")) and "=" in line and ":" in line.split("=", 1)[0]:
            key, value = line.split("=", 1)
            cache[key.split(":", 1)[0]] = value
    return cache


def machine(build: Path) -> list[str]:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    flags = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    simd = [f for f in ("sse4_2", "avx2", "fma", "avx512f", "avx512bw", "avx512vl") if f in flags]
    cache = cmake_cache(build)
    compiler = cache.get("CMAKE_CXX_COMPILER", "c++")
    version = subprocess.run([compiler, "--version"], capture_output=True, text=True).stdout.splitlines()
    build_type = cache.get("CMAKE_BUILD_TYPE", "")
    flags_used = " ".join(f for f in (cache.get("CMAKE_CXX_FLAGS", ""),
                                      cache.get(f"CMAKE_CXX_FLAGS_{build_type.upper()}", "")) if f)
    mem_kib = 0
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                mem_kib = int(line.split()[1])
    except OSError:
        pass
    os_name = platform.platform()
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                os_name = line.split("=", 1)[1].strip('"')
    except OSError:
        pass
    data_dir = Path(cache.get("ACTTOK_SHARED_DATA_DIR", ""))
    sets = sorted(p.parent.name for p in data_dir.glob("*/actions.csv")) if data_dir.is_dir() else []
    return [
        f"CPU: {cpu}, {os.cpu_count()} logical cores; SIMD: {', '.join(simd) or 'none detected'}",
        f"memory: {mem_kib / 2**20:.1f} GiB; OS: {os_name}",
        f"compiler: {version[0] if version else compiler}",
        f"flags: {flags_used or '(none)'} (CMake {build_type}; no -march: the DCT and chunking kernels are compiled "
        "per instruction set and picked at run time)",
        "shared datasets: " + (", ".join(sets) if sets else "absent (the cases that need them report a skip)"),
        f"load average when the run started: {' '.join(Path('/proc/loadavg').read_text().split()[:3])}",
    ]


def si(value: float) -> str:
    for scale, suffix in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if abs(value) >= scale:
            return f"{value / scale:.3g}{suffix}"
    return f"{value:.3g}"


def time_text(value: float, unit: str) -> str:
    ns = value * {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]
    for scale, suffix in ((1e9, "s"), (1e6, "ms"), (1e3, "µs")):
        if ns >= 10 * scale:
            return f"{ns / scale:,.4g} {suffix}"
    return f"{ns:,.4g} ns"


def benchmark_table(results: dict) -> list[str]:
    rows = [b for b in results["benchmarks"]
            if b.get("run_type") == "iteration" or b.get("aggregate_name") == "median"]
    counters = [c for c in RATE_COUNTERS if any(c in b for b in rows)]
    lines = ["| case | CPU time | wall time | " + " | ".join(counters) + (" |" if counters else "|"),
             "|---|---:|---:|" + "---:|" * len(counters)]
    for b in rows:
        if b.get("error_occurred"):
            lines.append(f"| `{b['run_name']}` | skipped: {b.get('error_message', '')} | |" + " |" * len(counters))
            continue
        name = f"`{b['run_name']}`" + (f" ({b['label']})" if b.get("label") else "")
        cells = [si(b[c]) if c in b else "" for c in counters]
        lines.append(f"| {name} | {time_text(b['cpu_time'], b['time_unit'])} | {time_text(b['real_time'], b['time_unit'])} | "
                     + " | ".join(cells)
                     + (" |" if cells else "|"))
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", type=Path, default=ROOT / "build-results", help="build directory (Release)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--data-dir", default=os.environ.get("ACTTOK_DATA_DIR"), help="the shared datasets")
    ap.add_argument("--quick", action="store_true", help="short runs for a loaded machine (recorded in the file)")
    ap.add_argument("--no-peer", action="store_true", help="skip the peer comparison (bench/peer/run)")
    ap.add_argument("--filter", default="", help="--benchmark_filter for every executable")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--peer-timeout", type=int, default=3600, help="seconds before the peer comparison is abandoned")
    args = ap.parse_args()
    build = args.build.resolve()

    configure = ["cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                 "-DACTTOK_BUILD_BENCHMARKS=ON", "-DACTTOK_BUILD_TESTS=OFF", "-DACTTOK_BUILD_EXAMPLES=OFF"]
    if args.data_dir:
        configure.append(f"-DACTTOK_SHARED_DATA_DIR={Path(args.data_dir).resolve()}")
    run(configure, stdout=subprocess.DEVNULL)
    # The data directory is shown by name, not by this machine's path.
    configure_shown = [c if not c.startswith("-DACTTOK_SHARED_DATA_DIR=") else '-DACTTOK_SHARED_DATA_DIR="$ACTTOK_DATA_DIR"'
                       for c in configure]
    benches = sorted("acttok_" + p.stem for p in (ROOT / "bench").glob("bench_*.cpp"))
    run(["cmake", "--build", str(build), "--target", *benches, f"-j{args.jobs}"], stdout=subprocess.DEVNULL)

    mode = (["--benchmark_min_time=0.05"] if args.quick else
            ["--benchmark_min_time=0.5", "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true"])
    if args.filter:
        mode.append(f"--benchmark_filter={args.filter}")
    started = datetime.datetime.now(datetime.timezone.utc)
    about_machine = machine(build)
    sections, commands = [], [shown(configure_shown) + " > /dev/null",
                              shown(["cmake", "--build", str(build), "--target", *benches, f"-j{args.jobs}"])]
    results_dir = build / "results"
    results_dir.mkdir(parents=True, exist_ok=True)
    all_results: dict[str, dict] = {}
    for bench in benches:
        exe = build / "bench" / bench
        out = results_dir / f"{bench}.json"
        cmd = [str(exe), *mode]
        commands.append(shown(cmd))
        run([*cmd, "--benchmark_format=console", f"--benchmark_out={out}", "--benchmark_out_format=json"],
            stdout=sys.stderr)
        results = json.loads(out.read_text())
        all_results[bench] = results
        sections += [f"## `{bench}`", "", *benchmark_table(results), ""]

    peer = ROOT / "bench" / "peer" / "run"
    peer_args = (["--sequences", "2000", "--dct-chunks", "2048", "--chunks", "1000", "--reps", "1"] if args.quick
                 else ["--sequences", "20000", "--dct-chunks", "8192", "--reps", "5"])
    # An unreachable package registry fails the peer run in seconds instead of npm's minutes of retries.
    peer_env = dict(os.environ, ACTTOK_PEER_BUILD=str(build / "peer"), npm_config_fetch_retries="0",
                    npm_config_fetch_timeout="20000")
    sections += ["## Peer comparison (`bench/peer/run`)", ""]
    if args.no_peer:
        sections += ["Not run (`--no-peer`).", ""]
    elif not os.access(peer, os.X_OK):
        print("generate_results: bench/peer/run is absent; the peer comparison is left out", file=sys.stderr)
        sections += ["Not run: `bench/peer/run` is not in this source tree.", ""]
    else:
        commands.append(shown([str(peer), *peer_args]))
        try:
            proc = subprocess.run([str(peer), *peer_args], capture_output=True, text=True, env=peer_env,
                                  timeout=args.peer_timeout)
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            proc = subprocess.CompletedProcess(e.cmd, 124, out, f"timed out after {args.peer_timeout} s")
        if proc.returncode == 0:
            sections += ["```", proc.stdout.rstrip(), "```", ""]
        else:
            # The failure's last lines, without this machine's paths (its home folder and the source tree).
            lines = [line for line in (proc.stderr or proc.stdout).strip().splitlines() if "complete log" not in line]
            tail = "\n".join(lines[-8:]).replace(str(ROOT), ".").replace(str(Path.home()), "~")
            print(f"generate_results: bench/peer/run failed (exit {proc.returncode}); the file records why:\n{tail}",
                  file=sys.stderr)
            sections += [f"Not measured: `bench/peer/run` exited with code {proc.returncode}. Its last lines:", "",
                         "```", tail, "```", ""]

    finished = datetime.datetime.now(datetime.timezone.utc)
    intro = (
        "Written by `bench/generate_results.py" + (" --quick" if args.quick else "") + "`; do not edit by hand, run "
        "the script again to replace it. Throughputs are per core: Google Benchmark's rates divide by CPU time, "
        "so another job on the machine costs wall time more than the figures. Each case is "
        + ("**one short run** (`--quick`: `--benchmark_min_time=0.05`, one repetition), so expect ±20% noise."
           if args.quick else "the median of 3 repetitions of at least 0.5 s.")
        + " Cases marked `real_time` (the thread-count cases) report rates per wall-clock second.")
    text = [
        "# acttok performance",
        "",
        *textwrap.wrap(intro, 118, break_on_hyphens=False),
        "",
        f"Run from {started:%Y-%m-%d %H:%M} to {finished:%H:%M} UTC.",
        "",
        "## Summary",
        "",
        *summary_table(all_results, build, [m for m in mode if not m.startswith("--benchmark_filter")]),
        "",
        "## Machine",
        "",
        "```",
        *about_machine,
        "```",
        "",
        "## Commands",
        "",
        "```sh",
        *commands,
        "```",
        "",
        *textwrap.wrap("Case names are `BM_<what>/<arguments>`; the argument names are in each benchmark's source "
                       "(`bench/bench_<area>.cpp`). `chunks/s` counts chunks encoded, decoded or transformed per "
                       "second.", 118, break_on_hyphens=False),
        "",
        *sections,
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    partial = args.out.with_suffix(".md.partial")
    partial.write_text("\n".join(text).rstrip() + "\n")
    partial.replace(args.out)
    print(f"generate_results: wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

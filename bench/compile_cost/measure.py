#!/usr/bin/env python3
"""Compile cost of acttok against its own dependencies, timed alternately in one run.

Compiles each translation unit of this folder with the same compiler and flags, round after round in alternating
order (so a change in the machine's load hits every file alike), and prints the median wall time, CPU time (user + system:
the compiler is single-threaded, so on a loaded machine this moves less than the wall time) and peak memory of each,
and their ratios to baseline.cpp (Eigen/Dense + nlohmann/json, included and unused):

  bench/compile_cost/measure.py [--rounds 5] [--cxx g++] [--flags "-O2"] [--units umbrella,...] [--json out.json]

std_headers is generated: the baseline plus every standard header acttok's headers include, the part of the
umbrella's cost that is the standard library's. fast_round_trip_extern is fast_round_trip.cpp compiled with
ACTTOK_EXTERN_TEMPLATES: its cost in a program that compiles the paradigms once, in another file.

The targets the project holds itself to: umbrella.cpp <= 2x the baseline, fast_round_trip.cpp <= 5x (judged on
the wall time).
"""
import argparse
import json
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
UNITS = ["baseline", "std_headers", "umbrella", "fast_round_trip", "fast_round_trip_extern", "fast_own_headers",
         "any_tokenizer_by_name"]
# Units that compile another unit's source with extra flags: fast_round_trip_extern is one translation unit of a
# program in the explicit-instantiation mode (the paradigms compiled once, in another file).
VARIANTS = {"fast_round_trip_extern": ("fast_round_trip", ["-DACTTOK_EXTERN_TEMPLATES"])}
TARGETS = {"umbrella": 2.0, "fast_round_trip": 5.0}


def eigen_include():
    for d in ("/usr/include/eigen3", "/usr/local/include/eigen3"):
        if os.path.isdir(d):
            return d
    sys.exit("measure.py: Eigen 3 headers not found (apt-get install libeigen3-dev)")


def standard_headers():
    """The standard headers (#include <name>, no extension) that acttok's headers include."""
    found = set()
    for folder, _, files in os.walk(os.path.join(ROOT, "include")):
        for name in files:
            with open(os.path.join(folder, name), encoding="utf-8") as f:
                found.update(re.findall(r"^#include <([a-z_]+)>", f.read(), re.M))
    return sorted(found)


def source_of(unit, out_dir):
    if unit in VARIANTS:
        return source_of(VARIANTS[unit][0], out_dir)
    if unit != "std_headers":
        return os.path.join(HERE, unit + ".cpp")
    path = os.path.join(out_dir, "std_headers.cpp")
    if not os.path.exists(path):
        with open(path, "w") as f:
            f.write("#include <Eigen/Dense>\n#include <nlohmann/json.hpp>\n")
            f.writelines(f"#include <{h}>\n" for h in standard_headers())
            f.write("int main() { return 0; }\n")
    return path


def compile_command(cxx, flags, unit, out_dir):
    extra = VARIANTS[unit][1] if unit in VARIANTS else []
    return [cxx, "-std=c++20", *flags, *extra, "-I", os.path.join(ROOT, "include"), "-I", eigen_include(), "-c",
            source_of(unit, out_dir), "-o", os.path.join(out_dir, unit + ".o")]


def compile_once(cxx, flags, unit, out_dir):
    cmd = compile_command(cxx, flags, unit, out_dir)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"measure.py: {' '.join(cmd)} failed:\n{proc.stderr[-4000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return seconds, cpu


def peak_memory_kb(cxx, flags, unit, out_dir):
    cmd = ["/usr/bin/time", "-f", "%M", *compile_command(cxx, flags, unit, out_dir)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    lines = [l for l in proc.stderr.strip().splitlines() if re.fullmatch(r"\d+", l.strip())]
    return int(lines[-1]) if lines else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--cxx", default=os.environ.get("CXX", "g++"))
    ap.add_argument("--flags", default="-O2")
    ap.add_argument("--units", help="comma-separated units to measure besides the baseline (default: all)")
    ap.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args()
    flags = args.flags.split()
    units = UNITS
    if args.units:
        units = ["baseline"] + [u for u in args.units.split(",") if u != "baseline"]
        unknown = [u for u in units if u not in UNITS]
        if unknown:
            ap.error(f"unknown unit {unknown[0]}, expected one of {', '.join(UNITS)}")
    version = subprocess.run([args.cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    times = {u: [] for u in units}
    cpu_times = {u: [] for u in units}
    with tempfile.TemporaryDirectory() as out_dir:
        for r in range(args.rounds):
            order = units if r % 2 == 0 else list(reversed(units))
            for u in order:
                wall, cpu = compile_once(args.cxx, flags, u, out_dir)
                times[u].append(wall)
                cpu_times[u].append(cpu)
        memory = {}
        if os.path.exists("/usr/bin/time"):
            memory = {u: peak_memory_kb(args.cxx, flags, u, out_dir) for u in units}
    base = statistics.median(times["baseline"])
    cpu_base = statistics.median(cpu_times["baseline"])
    print(f"compile cost, {args.cxx} {' '.join(flags)} ({version}), {platform.machine()}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end; median of {args.rounds} "
          f"alternating rounds")
    print(f"{'translation unit':<24} {'seconds':>8} {'x baseline':>11} {'CPU s':>7} {'x baseline':>11} "
          f"{'peak MB':>8}  target")
    result = {"compiler": version, "flags": flags, "rounds": args.rounds, "units": {}}
    failed = []
    for u in units:
        med = statistics.median(times[u])
        ratio = med / base
        cpu = statistics.median(cpu_times[u])
        mb = memory.get(u)
        target = TARGETS.get(u)
        verdict = "" if target is None else (f"<= {target:g}x " + ("met" if ratio <= target else "MISSED"))
        if target is not None and ratio > target:
            failed.append(u)
        print(f"{u:<24} {med:8.2f} {ratio:11.2f} {cpu:7.2f} {cpu / cpu_base:11.2f} "
              f"{(mb or 0) / 1024:8.0f}  {verdict}")
        result["units"][u] = {"seconds": med, "ratio": ratio, "cpu_seconds": cpu, "cpu_ratio": cpu / cpu_base,
                              "peak_kb": mb, "all_seconds": times[u]}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

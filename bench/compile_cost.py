#!/usr/bin/python3
"""compile_cost.py BUILD_DIR [BUILD_DIR ...]: the CPU time each build directory's compilation
takes, measured side by side.

Each directory's compile_commands.json (CMAKE_EXPORT_COMPILE_COMMANDS, on in this project)
gives its compiler commands. They run two at a time, one directory's command after the other's
in turn, so that the machine's drift over the minutes this takes falls on every directory alike;
each command's CPU time (user and system) comes from wait4. Objects go to a temporary directory,
the build directories are left as they are. The Python module and the benchmarks are left out,
as the sanitizer build does not compile them. Configure each directory first (CMake writes the
batches' sources and the reader study's page then). docs/performance.md ("The two builds made
cheaper") has what it measured.
"""
import itertools
import json
import os
import shlex
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def commands(build, index, objects):
    with open(os.path.join(build, "compile_commands.json"), encoding="utf-8") as f:
        entries = json.load(f)
    found = []
    for n, entry in enumerate(entries):
        if "/python/" in entry["file"] or "/bench/" in entry["file"]:
            continue
        args = shlex.split(entry["command"])
        args[args.index("-o") + 1] = os.path.join(objects, f"{index}_{n}.o")
        for flag in ("-MF", "-MT"):  # the dependency file ninja reads stays untouched
            if flag in args:
                at = args.index(flag)
                del args[at:at + 2]
        args = [a for a in args if a != "-MD"]
        found.append((index, entry["file"], args, entry["directory"]))
    return found


def cpu_seconds(job):
    index, source, args, directory = job
    child = subprocess.Popen(args, cwd=directory, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    return index, source, usage.ru_utime + usage.ru_stime, status


def main():
    builds = sys.argv[1:]
    if not builds:
        sys.exit(__doc__)
    with tempfile.TemporaryDirectory(prefix="compile-cost-") as objects:
        lists = [commands(b, i, objects) for i, b in enumerate(builds)]
        jobs = [j for turn in itertools.zip_longest(*lists) for j in turn if j]
        total = [0.0] * len(builds)
        failed = 0
        with ThreadPoolExecutor(2) as pool:
            for index, source, seconds, status in pool.map(cpu_seconds, jobs):
                total[index] += seconds
                if status != 0:
                    failed += 1
                    print(f"failed: {builds[index]}: {source}", file=sys.stderr)
    for build, seconds, listed in zip(builds, total, lists):
        print(f"{build}: {seconds:.1f} CPU s in {len(listed)} translation units")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

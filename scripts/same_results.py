#!/usr/bin/python3
"""same_results.py REFERENCE DIR...: do these study directories hold the same results?

Compares each DIR with REFERENCE: results.json with the keys that say how a run ran (seconds,
threads, ranks, peak memory, each point's seconds) set aside, and every other file byte for
byte (the report's HTML aside, since it names the directory). Prints one line per DIR and
exits with status 1 when any differs or is incomplete (docs/cluster.md).
"""
import json
import os
import sys

RUN_KEYS = ("seconds", "threads", "ranks", "peak_memory_bytes", "saved_at")


def results(directory):
    with open(os.path.join(directory, "results.json")) as f:
        r = json.load(f)
    complete = r.get("complete") is True
    for k in RUN_KEYS:
        r.pop(k, None)
    for p in r.get("points", []):
        p.pop("seconds", None)
    return r, complete


def files(directory):
    out = {}
    for root, _, names in os.walk(directory):
        for n in names:
            if n in (".stereobs-lock", "results.json", "report.html"):
                continue
            path = os.path.join(root, n)
            with open(path, "rb") as f:
                out[os.path.relpath(path, directory)] = f.read()
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    ref = sys.argv[1]
    ref_results, ref_complete = results(ref)
    ref_files = files(ref)
    ok = ref_complete
    if not ref_complete:
        print(f"{ref}: incomplete")
    for d in sys.argv[2:]:
        r, complete = results(d)
        f = files(d)
        why = []
        if not complete:
            why.append("incomplete")
        if r != ref_results:
            why.append("results.json differs")
        if sorted(f) != sorted(ref_files):
            why.append("other files: " + ", ".join(sorted(set(f) ^ set(ref_files))[:5]))
        else:
            why += [f"{k} differs" for k in f if f[k] != ref_files[k]][:5]
        print(f"{d}: " + ("the same results as " + ref if not why else "; ".join(why)))
        ok = ok and not why
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

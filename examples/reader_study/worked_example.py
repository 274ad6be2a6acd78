#!/usr/bin/python3
"""The reader study from start to end with simulated readers (docs/readers.md#a-worked-example):

    worked_example.py [--stereobs build/apps/stereobs] [--out out/reader_example]
                      [--readers 4] [--cases 50] [--set KEY=VALUE ...]

1. stereobs reader-study make: the default study's images as cases, the models' ratings;
2. stereobs reader-study serve: the server, on a free port of 127.0.0.1;
3. simulated_readers.py: each reader reads every case through the server, as the page does;
4. stereobs mrmc: the readers beside the model observers, into OUT/analysis.
"""
import argparse
import os
import shutil
import signal
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--stereobs", default=os.path.join(ROOT, "build", "apps", "stereobs"))
    p.add_argument("--out", default=os.path.join(ROOT, "out", "reader_example"))
    p.add_argument("--readers", type=int, default=4)
    p.add_argument("--cases", type=int, default=50)
    p.add_argument("--set", action="append", default=[], dest="sets")
    a = p.parse_args()

    shutil.rmtree(a.out, ignore_errors=True)
    study = os.path.join(a.out, "study")
    names = ",".join(f"reader{i + 1}" for i in range(a.readers))
    make = [a.stereobs, "reader-study", "make", "--out", study, "--crosstalk", "none",
            "--cases", str(a.cases), "--readers", names,
            "--set", 'observer.list=["hotelling:stereo", "hotelling:left", "cho:stereo", '
                     '"cho:left"]', "--set", "observer.internal_noise=0.1"]
    for kv in a.sets:
        make += ["--set", kv]
    subprocess.run(make, check=True)

    server = subprocess.Popen([a.stereobs, "reader-study", "serve", study, "--port", "0"],
                              stdout=subprocess.PIPE, text=True)
    links = []
    try:
        while len(links) < a.readers:
            line = server.stdout.readline()
            if not line:
                sys.exit("the server stopped before it printed every reader's link")
            print(line, end="")
            if line.startswith("reader "):
                links.append(line.split(": ", 1)[1].strip())
        subprocess.run(["/usr/bin/python3", os.path.join(HERE, "simulated_readers.py")] + links,
                       check=True)
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=30)

    subprocess.run([a.stereobs, "mrmc", study, "--out", os.path.join(a.out, "analysis")],
                   check=True)


if __name__ == "__main__":
    main()

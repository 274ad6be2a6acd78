#!/usr/bin/python3
"""Simulated readers for a served reader study: each reads every case through the server's API,
as the page does, and answers from the images alone (never the truth).

    simulated_readers.py LINK [LINK ...] [--noise 0.5] [--seed 1]

Each LINK is a reader's link as `stereobs reader-study serve` prints it. A simulated reader
looks at the location cue's region of each eye it is shown: its statistic is the region's mean
minus the mean of a ring around it, averaged over the eyes shown, plus Gaussian internal noise
(--noise, in units of the statistic's spread on the training cases). Rating: the statistic's
place among four cut points (1-5), or 0-100; 2AFC: the interval with the larger statistic.
"""
import argparse
import io
import json
import random
import statistics
import urllib.parse
import urllib.request

from PIL import Image


def get(base, path, token, raw=False):
    sep = "&" if "?" in path else "?"
    with urllib.request.urlopen(f"{base}{path}{sep}t={token}", timeout=30) as r:
        data = r.read()
    return data if raw else json.loads(data)


def post(base, path, token, body):
    req = urllib.request.Request(f"{base}{path}?t={token}", data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"}, method="POST")
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


class Reader:
    def __init__(self, link, noise, seed):
        parts = urllib.parse.urlsplit(link)
        self.base = f"{parts.scheme}://{parts.netloc}"
        self.token = urllib.parse.parse_qs(parts.query)["t"][0]
        self.study = get(self.base, "/api/study", self.token)
        self.noise = noise
        self.rng = random.Random(seed)
        self.spread = None
        self.seen = []

    def eye_statistic(self, case, eye):
        png = get(self.base, f"/api/image?case={case}&eye={eye}", self.token, raw=True)
        img = Image.open(io.BytesIO(png))
        scale = 257.0 if img.mode.startswith("I") else 1.0
        px = img.load()
        box = self.study["cue_boxes"][eye]
        x0, y0, n = box["x0"], box["y0"], box["size"]
        inside, ring = [], []
        for y in range(y0 - n, y0 + 2 * n):
            for x in range(x0 - n, x0 + 2 * n):
                if 0 <= x < img.width and 0 <= y < img.height:
                    v = px[x, y] / scale
                    (inside if x0 <= x < x0 + n and y0 <= y < y0 + n else ring).append(v)
        return statistics.fmean(inside) - statistics.fmean(ring)

    def statistic(self, case, modality):
        eyes = ["left", "right"] if modality == "stereo" else [modality]
        s = statistics.fmean(self.eye_statistic(case, e) for e in eyes)
        spread = self.spread or 1.0
        return s / spread + self.noise * self.rng.gauss(0, 1)

    def rating(self, z):
        if self.study["scale"] == "0-100":
            return max(0, min(100, round(50 + 20 * z)))
        return 1 + sum(z > c for c in (-1.0, -0.3, 0.3, 1.0))

    def run(self):
        answered = 0
        while True:
            state = get(self.base, "/api/state", self.token)
            n = state["next"]
            if n is None:
                return answered
            if n["phase"] == "training" and self.spread is None:
                stats = [self.statistic(c["id"], "left") for c in self.study["training"]]
                self.spread = statistics.pstdev(stats) or 1.0
            body = {"phase": n["phase"], "modality": n["modality"], "item": n["item"],
                    "response_ms": self.rng.randint(800, 4000),
                    "mode": "rows", "swap_eyes": False}
            if self.study["task"] == "2afc":
                a, b = (self.statistic(c, n["modality"]) for c in n["cases"])
                body["choice"] = 1 if a > b else 2
            else:
                z = self.statistic(n["cases"][0], n["modality"])
                body["rating"] = self.rating(z - 0.5)
            post(self.base, "/api/answer", self.token, body)
            answered += 1


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("links", nargs="+")
    p.add_argument("--noise", type=float, default=0.5)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    for i, link in enumerate(a.links):
        n = Reader(link, a.noise, a.seed + i).run()
        print(f"reader {i + 1}: {n} answers")


if __name__ == "__main__":
    main()

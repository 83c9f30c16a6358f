#!/usr/bin/env python3
"""Read the value-axis tick labels of the viewer's own time-series views from
pictures of single views (scripts/screenshot.py --view), and fail when one has
fewer than three.

Usage: axis-ticks.py [--min 3] VIEW.png...

The viewer draws a time-series view's value ticks in a strip at its left
edge, up to the plot's frame: the first column from the left that is a
continuous grey line (at least 70 % of its rows). The strip is upscaled four
times and inverted (dark text on light: what Tesseract reads best), then read
by `tesseract --psm 6`; each line of the result holding a number is one
labelled tick. Exit 1 when a view has fewer than --min.
"""
import argparse
import re
import subprocess
import sys

from PIL import Image, ImageOps

NUMBER = re.compile(r"^[\-−–]?\s*\d[\d\s.,]*$")


def ticks(path):
    im = Image.open(path).convert("L")
    w, h = im.size
    px = im.load()
    edge = min(80, w)
    for x in range(8, min(140, w)):
        grey = sum(1 for y in range(h) if 25 <= px[x, y] <= 140)
        if grey >= 0.7 * h:
            edge = x
            break
    strip = im.crop((0, 0, max(edge - 1, 4), h))
    strip = ImageOps.invert(strip).resize((strip.width * 4, strip.height * 4), Image.LANCZOS)
    tmp = path + ".axis.png"
    strip.save(tmp)
    out = subprocess.run(["tesseract", tmp, "-", "--psm", "6"], capture_output=True, text=True).stdout
    return [line.strip() for line in out.splitlines() if NUMBER.match(line.strip())]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--min", type=int, default=3)
    ap.add_argument("pictures", nargs="+")
    a = ap.parse_args()
    failed = False
    for p in a.pictures:
        t = ticks(p)
        ok = len(t) >= a.min
        failed |= not ok
        print(f"{'' if ok else 'TOO FEW TICKS '}{p}: {len(t)} value ticks read {t}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

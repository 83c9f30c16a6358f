#!/usr/bin/env python3
"""Write a synthetic accelerometer record for the gallery and the README: a z = 19
mesh tone at a shaft speed 0.8 % below 3785 rpm, its first harmonic, amplitude
modulation at the shaft rate, and (unless --healthy) an impulse once per
revolution, plus noise; CSV with a time column and two channels (accel, tach).
Usage: synthetic-measurement.py OUT.csv [--healthy] [--seconds S]"""
import argparse
import math
import random

p = argparse.ArgumentParser(description=__doc__.split("Usage:")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("out", help="the CSV to write")
p.add_argument("--healthy", action="store_true", help="no impulse, weaker modulation")
p.add_argument("--seconds", type=float, default=2.0, help="record length (default 2 s)")
a = p.parse_args()
out, healthy, seconds = a.out, a.healthy, a.seconds
fs, z = 20000.0, 19
fr = 3785 / 60 * (1 - 0.008)
random.seed(2 if healthy else 1)
with open(out, "w") as f:
    f.write("time_s,accel,tach\n")
    for i in range(int(fs * seconds)):
        t = i / fs
        th = 2 * math.pi * fr * t
        ph = (th / (2 * math.pi)) % 1.0
        am = 0.05 if healthy else 0.2
        v = (1 + am * math.cos(th)) * math.cos(z * th) + 0.3 * math.cos(2 * z * th)
        if not healthy and ph < 2e-3:
            v += 2.0
        v += 0.05 * random.gauss(0, 1)
        tach = 5.0 if ph < 0.01 else 0.0
        f.write(f"{t:.7f},{v:.5f},{tach:.1f}\n")

#!/usr/bin/env python3
"""Write a synthetic accelerometer record for the gallery and the README: a z = 19
mesh tone at a shaft speed 0.8 % below 3785 rpm, its first harmonic, amplitude
modulation at the shaft rate, and (unless --healthy) an impulse once per
revolution, plus noise; CSV with a time column and two channels (accel, tach).
The noise is SplitMix64 through Box-Muller, as in src/measured/synthetic.rs, so
this script and `gearscope publish` (the measured-signal lesson) write the
same record.
Usage: synthetic-measurement.py OUT.csv [--healthy] [--seconds S]"""
import argparse
import math

p = argparse.ArgumentParser(description=__doc__.split("Usage:")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("out", help="the CSV to write")
p.add_argument("--healthy", action="store_true", help="no impulse, weaker modulation")
p.add_argument("--seconds", type=float, default=2.0, help="record length (default 2 s)")
a = p.parse_args()
out, healthy, seconds = a.out, a.healthy, a.seconds
fs, z = 20000.0, 19
fr = 3785 / 60 * (1 - 0.008)
M64 = (1 << 64) - 1
state = 2 if healthy else 1


def next64():
    """SplitMix64 (Steele, Lea & Flood, OOPSLA 2014)."""
    global state
    state = (state + 0x9E3779B97F4A7C15) & M64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


def gauss():
    """Standard normal by Box-Muller (cosine branch) from two 53-bit uniforms."""
    u1 = (next64() >> 11) * (1.0 / 9007199254740992.0)
    u2 = (next64() >> 11) * (1.0 / 9007199254740992.0)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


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
        v += 0.05 * gauss()
        tach = 5.0 if ph < 0.01 else 0.0
        f.write(f"{t:.7f},{v:.5f},{tach:.1f}\n")

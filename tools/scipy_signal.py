"""Time SciPy on the same input as benches/signal.rs, in the same run.

Usage: python3 scipy_signal.py INPUT.f64 FS [DISPLACEMENT_OUT.f64]
INPUT.f64 is the raw little-endian float64 signal that the Rust bench wrote;
the chain's displacement is written back to DISPLACEMENT_OUT.f64 if given.
Prints one JSON line: the best-of-3 seconds for each task and a checksum.
"""
import json
import sys
import time

import numpy as np
from scipy import signal
from scipy.integrate import cumulative_trapezoid

x = np.fromfile(sys.argv[1], dtype="<f8")
fs = float(sys.argv[2])
sos = signal.butter(6, 0.5, "highpass", fs=fs, output="sos")
dt = 1.0 / fs


def chain():
    a = signal.sosfiltfilt(sos, x)
    v = signal.sosfiltfilt(sos, cumulative_trapezoid(a, dx=dt, initial=0))
    return signal.sosfiltfilt(sos, cumulative_trapezoid(v, dx=dt, initial=0))


def welch():
    return signal.welch(x, fs=fs, window="hann", nperseg=512, noverlap=256, detrend="constant", scaling="density")


def best(f):
    times = []
    out = None
    for _ in range(3):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


t_chain, d = best(chain)
t_welch, (_, p) = best(welch)
if len(sys.argv) > 3:
    np.ascontiguousarray(d).astype("<f8").tofile(sys.argv[3])
print(json.dumps({"chain_s": t_chain, "welch_s": t_welch, "chain_last": float(d[len(d) // 2]), "welch_sum": float(p.sum())}))

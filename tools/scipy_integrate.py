"""`drumval integrate` done with pandas and SciPy, for benches/ingest.rs.

Usage: python3 scipy_integrate.py IN.csv OUT.csv ORDER HIGHPASS_HZ REPEATS [D_OUT.f64]
Reads the `t,x` log with pandas.read_csv, runs the paper's chain on x
(zero-phase Butterworth high-pass, cumulative trapezoid, high-pass,
cumulative trapezoid, high-pass: scipy.signal.sosfiltfilt and
scipy.integrate.cumulative_trapezoid, the sample rate from the t column) and
writes t,input,velocity,displacement with DataFrame.to_csv (shortest
round-trip floats), REPEATS times. Prints one JSON line: the best seconds of
the whole, and of its read, chain and write, and the versions. With
D_OUT.f64 the displacement is written there for the agreement check.
"""
import json
import sys
import time

import numpy as np
import pandas as pd
import scipy
from scipy import signal
from scipy.integrate import cumulative_trapezoid

src, dst, order, hp, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])


def once():
    t0 = time.perf_counter()
    df = pd.read_csv(src)
    t, x = df["t"].to_numpy(), df["x"].to_numpy()
    t1 = time.perf_counter()
    fs = (len(t) - 1) / (t[-1] - t[0])
    sos = signal.butter(order, hp, "highpass", fs=fs, output="sos")
    a = signal.sosfiltfilt(sos, x)
    v = signal.sosfiltfilt(sos, cumulative_trapezoid(a, dx=1 / fs, initial=0))
    d = signal.sosfiltfilt(sos, cumulative_trapezoid(v, dx=1 / fs, initial=0))
    t2 = time.perf_counter()
    pd.DataFrame({"t": t, "input": x, "velocity": v, "displacement": d}).to_csv(dst, index=False)
    t3 = time.perf_counter()
    return (t3 - t0, t1 - t0, t2 - t1, t3 - t2), d


best, d = None, None
for _ in range(repeats):
    times, d = once()
    if best is None or times[0] < best[0]:
        best = times
if len(sys.argv) > 6:
    np.ascontiguousarray(d).astype("<f8").tofile(sys.argv[6])
print(json.dumps({"seconds": best[0], "read_s": best[1], "chain_s": best[2], "write_s": best[3],
                  "pandas": pd.__version__, "scipy": scipy.__version__, "numpy": np.__version__}))

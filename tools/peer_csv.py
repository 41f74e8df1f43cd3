"""Time polars.read_csv and pandas.read_csv on a CSV, for benches/ingest.rs.

Usage: python3 peer_csv.py FILE.csv REPEATS [X_OUT.f64]
Reads FILE.csv REPEATS times with each reader and prints one JSON line: the
best seconds of each and the versions. With X_OUT.f64, polars' `x` column is
written there (float64, little-endian) for the agreement check.
"""
import json
import sys
import time

path, repeats = sys.argv[1], int(sys.argv[2])
out = {}
try:
    import polars as pl

    best, df = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        df = pl.read_csv(path)
        best = min(best, time.perf_counter() - t0)
    out["polars_s"] = best
    out["polars"] = pl.__version__
    out["rows"] = df.height
    if len(sys.argv) > 3:
        df["x"].to_numpy().astype("<f8").tofile(sys.argv[3])
except ImportError as e:
    out["polars_error"] = str(e)
try:
    import pandas as pd

    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        pd.read_csv(path)
        best = min(best, time.perf_counter() - t0)
    out["pandas_s"] = best
    out["pandas"] = pd.__version__
except ImportError as e:
    out["pandas_error"] = str(e)
print(json.dumps(out))

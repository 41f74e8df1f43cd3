"""Serve timed reads of a CSV by polars.read_csv and pandas.read_csv, for
benches/ingest.rs, so that drumval and its peers take turns in one loop.

Usage: python3 peer_csv.py FILE.csv [X_OUT.f64]
Prints one JSON line first: the versions of the readers it has, and for a
missing one why (`polars_error`, `pandas_error`). Then, for each line on
stdin, `polars` or `pandas`, it reads FILE.csv once with that reader and
prints one JSON line, {"s": seconds}; the end of stdin ends it. With
X_OUT.f64, polars' `x` column from its first read is written there
(float64, little-endian) for the agreement check.
"""
import json
import sys
import time

path = sys.argv[1]
x_out = sys.argv[2] if len(sys.argv) > 2 else None
readers, hello = {}, {}
try:
    import polars as pl

    readers["polars"] = pl.read_csv
    hello["polars"] = pl.__version__
except ImportError as e:
    hello["polars_error"] = str(e)
try:
    import pandas as pd

    readers["pandas"] = pd.read_csv
    hello["pandas"] = pd.__version__
except ImportError as e:
    hello["pandas_error"] = str(e)
print(json.dumps(hello), flush=True)

for line in sys.stdin:
    name = line.strip()
    if name not in readers:
        print(json.dumps({"error": f"no reader {name!r}"}), flush=True)
        continue
    # The frame before is freed here, outside the time of this read.
    df = None
    t0 = time.perf_counter()
    df = readers[name](path)
    s = time.perf_counter() - t0
    if name == "polars" and x_out:
        df["x"].to_numpy().astype("<f8").tofile(x_out)
        x_out = None
    print(json.dumps({"s": s}), flush=True)

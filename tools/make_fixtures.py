"""Make the hand-made fixtures in tests/fixtures/good/ (deterministic).

headerless_si.csv: a headerless log of the shape an SI logger writes,
  millis, ax, ay, az (m/s^2), gx, gy, gz (rad/s), temperature (C), |a|;
  100 Hz, 5 s at rest (tilted), then 10 s of a 17.5 Hz drum vibration.
tagged_irregular.csv: a tagged log `Millis,Sensor,X,Y,Z` whose loop period
  wanders from 10 to 15 ms: A rows in g, G rows in deg/s, M rows (every
  fourth loop) in uT; 3 s at rest, then a 17.5 Hz vibration.

Run: python3 tools/make_fixtures.py (numpy only).
"""
import numpy as np

G = 9.80665
out = "tests/fixtures/good/"


def headerless():
    rng = np.random.default_rng(17)
    t = np.arange(0, 15, 0.01)
    on = (t > 5).astype(float)
    w = 2 * np.pi * 17.5
    tilt = 0.03
    ax = G * np.sin(tilt) + on * 20 * np.sin(w * t) + rng.normal(0, 0.02, t.size)
    ay = 0.15 + on * 20 * np.cos(w * t) + rng.normal(0, 0.02, t.size)
    az = G * np.cos(tilt) + rng.normal(0, 0.02, t.size)
    gx = 0.004 + rng.normal(0, 0.002, t.size)
    gy = -0.003 + rng.normal(0, 0.002, t.size)
    gz = 0.002 + on * 0.15 * np.sin(w * t + 0.3) + rng.normal(0, 0.002, t.size)
    temp = 19.9 + 0.01 * np.sin(t / 3) + rng.normal(0, 0.005, t.size)
    mag = np.sqrt(ax**2 + ay**2 + az**2)
    ms = np.round(t * 1000 + 5123).astype(int)
    with open(out + "headerless_si.csv", "w") as f:
        for row in zip(ms, ax, ay, az, gx, gy, gz, temp, mag):
            f.write("%d,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.2f,%.4f\n" % row)


def tagged():
    rng = np.random.default_rng(23)
    d, off, ms = 0.0, 0.0, []
    while d < 12000:
        ms.append(d)
        off = np.clip(off + 0.5 * (2 * rng.random() - 1), -2.5, 2.5)
        d += 12.5 + off
    ms = np.array(ms)
    t = ms / 1000
    w = 2 * np.pi * 17.5
    on = (t > 3).astype(float)
    lines = ["Millis,Sensor,X,Y,Z"]
    for i, (m, ti, o) in enumerate(zip(ms, t, on)):
        stamp = int(np.floor(1000 + m))
        ax = 0.02 + o * 2.0 * np.sin(w * ti) + rng.normal(0, 0.002)
        ay = 1.0 + o * 2.0 * np.cos(w * ti) + rng.normal(0, 0.002)
        az = 0.01 + rng.normal(0, 0.002)
        gz = 0.3 + o * 8.0 * np.sin(w * ti + 0.4) + rng.normal(0, 0.05)
        lines.append("%d,A,%.4f,%.4f,%.4f" % (stamp, ax, ay, az))
        lines.append("%d,G,%.3f,%.3f,%.3f" % (stamp, 0.2 + rng.normal(0, 0.05), -0.1 + rng.normal(0, 0.05), gz))
        if i % 4 == 0:
            lines.append("%d,M,%.2f,%.2f,%.2f" % (stamp, 20 + rng.normal(0, 0.3), -40 + rng.normal(0, 0.3), 30 + rng.normal(0, 0.3)))
    with open(out + "tagged_irregular.csv", "w") as f:
        f.write("\n".join(lines) + "\n")


headerless()
tagged()

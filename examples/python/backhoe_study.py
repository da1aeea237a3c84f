#!/usr/bin/env python3
"""The worked study of docs/python.md: the backhoe's bucket tip as the bucket cylinder strokes.

Loads models/backhoe.json, sweeps the bucket cylinder over 1.1 to 1.5 m at three boom cylinder
lengths (the arm cylinder at its value of the file's cycle at t = 0), and plots the bucket tip's path
in the side view, with the tip's path over the file's 10 s digging cycle for comparison.

    python3 examples/python/backhoe_study.py [--out docs/images/python/backhoe-bucket-sweep.png]

Needs the module (PYTHONPATH=build/python, or installed) and numpy; the plot needs matplotlib
(python3-matplotlib): without it the numbers are printed and the plot is left out, saying so.
"""
import argparse
import os

import numpy as np

import mbkin

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))

ap = argparse.ArgumentParser()
ap.add_argument("--model", default=os.path.join(SOURCE, "models", "backhoe.json"))
ap.add_argument("--out", default=os.path.join(SOURCE, "docs", "images", "python", "backhoe-bucket-sweep.png"))
args = ap.parse_args()

m = mbkin.load(args.model)
print(m.check())  # the counts and the assembly at t0, as `mbkin check` prints them

# the digging cycle: 10 s at 1 ms
run = m.simulate(t1=10.0, dt=1e-3)
assert run.ok, run.message
cycle_tip = run.output("bucket tip")  # (10001, 3): x, y, z in m

# the bucket cylinder swept at three boom cylinder lengths: a grid of 3 x 400 poses
bucket = np.linspace(1.1, 1.5, 400)
boom = np.array([1.55, 1.676, 1.80])
poses = m.sweep({"bucket cylinder": bucket, "boom cylinder": boom}, grid=True)
print(f"{len(poses)} poses: {poses.counts()}")
tip = poses.output("bucket tip")       # (1200, 3), NaN where a pose failed
angle = poses.output("bucket angle")   # (1200,), rad
for b in boom:
    on = (poses.values[:, 1] == b) & poses.ok
    reach = tip[on, 0]
    print(f"boom cylinder {b:.3f} m: tip x from {reach.min():.3f} to {reach.max():.3f} m, "
          f"bucket angle over {np.degrees(np.ptp(angle[on])):.1f} degrees")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (apt-get install python3-matplotlib): no plot drawn")
    raise SystemExit(0)

fig, (side, ang) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [1.4, 1]})
side.plot(cycle_tip[:, 0], cycle_tip[:, 2], color="0.7", lw=1, label="digging cycle (10 s)")
for b, colour in zip(boom, ("tab:blue", "tab:orange", "tab:green")):
    on = poses.values[:, 1] == b
    order = np.argsort(poses.values[on, 0])  # the grid is walked serpentine: sort by the stroke
    side.plot(tip[on, 0][order], tip[on, 2][order], color=colour, lw=2, label=f"boom cylinder {b:.3f} m")
    ang.plot(poses.values[on, 0][order], np.degrees(angle[on][order]), color=colour, lw=2)
side.set(xlabel="x (m)", ylabel="z (m)", title="bucket tip, bucket cylinder 1.1 to 1.5 m")
side.set_aspect("equal")
side.grid(alpha=0.3)
side.legend(fontsize=8)
ang.set(xlabel="bucket cylinder length (m)", ylabel="bucket angle (deg)",
        title="bucket angle to the arm (one curve: the boom does not change it)")
ang.grid(alpha=0.3)
fig.tight_layout()
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
fig.savefig(args.out, dpi=110)
print(f"plot written to {args.out}")

#!/usr/bin/env python3
"""The figures of issue 19 for the Python module, measured in one run (docs/python.md, "Speed"):

  1. the backhoe's 10 s cycle at 1 ms, Model.simulate, against the same call in C++;
  2. a batch of 100,000 backhoe poses (a grid of the three cylinders), Model.sweep with its arrays,
     against the same call in C++;
  3. `import mbkin` in a fresh interpreter.

The C++ side is benchmarks/python_baseline.cpp (target mbkin_python_baseline), which runs the very
code the module runs (python/run_core.hpp, python/sweep_core.hpp) with the module's flags (-O2), and
the same program with the configuration's flags (target mbkin_python_baseline_release, -O3 in
Release: the library as a C++ user builds it, which shows what the module's -O2 costs); both sides
are timed in this run, alternating (rounds of 8 simulations or 2 sweeps in a row on each side,
REPEATS rounds), and each figure is the best of its side, quoted as the ratio Python / C++. Writes benchmarks/results/python-<tag>.json.

  python3 benchmarks/python_bench.py --build /tmp/build [--repeats 5] [--tag cpu]

Run it on a quiet machine (load below 1.5): a build beside it changes the times.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
BACKHOE = os.path.join(SOURCE, "models", "backhoe.json")
# the grid of the batch: 50 x 50 x 40 = 100,000 poses over the cylinders' ranges of `mbkin sweep`'s test
GRID = [("boom cylinder", 1.5, 1.8, 50), ("arm cylinder", 1.5, 1.9, 50), ("bucket cylinder", 1.2, 1.4, 40)]


def machine():
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "load_before": os.getloadavg()[0]}


def baseline(exe, *args):
    p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True, help="the CMake build folder (module in python/)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--tag", default="cpu")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    a = ap.parse_args()
    pydir = os.path.join(a.build, "python")
    exe = os.path.join(pydir, "python_baseline")
    release = os.path.join(pydir, "python_baseline_release")
    subprocess.run(["cmake", "--build", a.build, "--target", "mbkin_python_baseline", "mbkin_python_baseline_release",
                    "mbkin_python"], check=True)
    host = machine()  # the load before the timings
    sys.path.insert(0, pydir)
    import numpy as np
    import mbkin

    m = mbkin.load(BACKHOE)
    values = {name: lo + (hi - lo) * np.arange(n) / (n - 1) for name, lo, hi, n in GRID}
    grid_args = [x for g in GRID for x in g]
    sim_py, sim_cpp, sweep_py, sweep_cpp, sim_rel, sweep_rel = [], [], [], [], [], []
    for _ in range(a.repeats):
        # alternate the sides, so that a drift of the machine's speed touches both
        # (each side runs 8 calls in a row in one process, so that both are as warm: the first calls
        # of a run pay for fresh memory and a CPU that has not yet sped up)
        sim_cpp += baseline(exe, "simulate", BACKHOE, 10.0, 1e-3, 8)["seconds"]
        sim_rel += baseline(release, "simulate", BACKHOE, 10.0, 1e-3, 8)["seconds"]
        for _ in range(8):
            t = time.perf_counter()
            run = m.simulate(t1=10.0, dt=1e-3)
            sim_py.append(time.perf_counter() - t)
            assert run.ok and len(run) == 10001, run.message
    for _ in range(a.repeats):
        b = baseline(exe, "sweep", BACKHOE, 2, *grid_args)
        sweep_cpp += b["seconds"]
        sweep_rel += baseline(release, "sweep", BACKHOE, 2, *grid_args)["seconds"]
        for _ in range(2):
            t = time.perf_counter()
            sw = m.sweep(values, grid=True)
            tip = sw.output("bucket tip")  # arrays included
            sweep_py.append(time.perf_counter() - t)
            assert len(sw) == 100000 and sw.solved == b["solved"] and tip.shape == (100000, 3)
    imports = []
    for _ in range(a.repeats):
        code = "import time; t = time.perf_counter(); import mbkin; print(time.perf_counter() - t)"
        env = dict(os.environ, PYTHONPATH=pydir)
        imports.append(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                                            check=True).stdout))
    with_numpy = []
    for _ in range(a.repeats):
        code = "import time; t = time.perf_counter(); import numpy, mbkin; print(time.perf_counter() - t)"
        env = dict(os.environ, PYTHONPATH=pydir)
        with_numpy.append(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                               env=env, check=True).stdout))
    res = {
        "machine": host,
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "repeats": a.repeats,
        "simulate": {"call": "backhoe 10 s at 1 ms (10,001 steps), sparse LU",
                     "python_s": sim_py, "cpp_s": sim_cpp, "ratio_best": min(sim_py) / min(sim_cpp),
                     "ratio_median": statistics.median(sim_py) / statistics.median(sim_cpp),
                     "limit": 1.2, "cpp_release_s": sim_rel,
                     "ratio_best_vs_release": min(sim_py) / min(sim_rel)},
        "sweep": {"call": "backhoe 100,000 poses (grid 50 x 50 x 40 of the three cylinders), arrays included",
                  "python_s": sweep_py, "cpp_s": sweep_cpp, "ratio_best": min(sweep_py) / min(sweep_cpp),
                  "ratio_median": statistics.median(sweep_py) / statistics.median(sweep_cpp),
                  "solved": int(sw.solved), "limit": 1.1, "cpp_release_s": sweep_rel,
                  "ratio_best_vs_release": min(sweep_py) / min(sweep_rel)},
        "import": {"import_mbkin_s": imports, "best_s": min(imports), "limit": 0.3,
                   "import_numpy_and_mbkin_s": with_numpy, "with_numpy_best_s": min(with_numpy)},
    }
    res["machine"]["load_after"] = os.getloadavg()[0]
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, f"python-{a.tag}.json")
    with open(path, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(f"simulate: Python {min(sim_py):.3f} s, C++ {min(sim_cpp):.3f} s, ratio {res['simulate']['ratio_best']:.3f} "
          f"(medians: {res['simulate']['ratio_median']:.3f}; <= 1.2)")
    print(f"sweep:    Python {min(sweep_py):.3f} s, C++ {min(sweep_cpp):.3f} s, ratio {res['sweep']['ratio_best']:.3f} "
          f"(medians: {res['sweep']['ratio_median']:.3f}; <= 1.1)")
    print(f"against C++ with the configuration's flags (-O3 in Release): simulate {min(sim_rel):.3f} s, "
          f"ratio {res['simulate']['ratio_best_vs_release']:.3f}; sweep {min(sweep_rel):.3f} s, "
          f"ratio {res['sweep']['ratio_best_vs_release']:.3f}")
    print(f"import mbkin: {min(imports) * 1e3:.1f} ms (<= 300 ms); with numpy: {min(with_numpy) * 1e3:.1f} ms")
    print(f"written to {path}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Charts and tables from the JSON that benchmarks/run writes (standard library only; draws with gnuplot).

    gemm_report.py --in DIR [--out DIR] [--charts DIR] [--tag TAG]

For every machine tag found in DIR (files gemm-cpu-<tag>.json, gemm-opencl-<tag>.json,
gemm-backhoe_step-<tag>.json; or only --tag) it writes into --charts (default: --out)
    gemm-speedup-<tag>.png   speed-up over the classical loop for the paper's shapes (Fig. 6 style)
    gemm-gflops-<tag>.png    GFLOP/s against n for every backend, log axes
    gemm-variants-<tag>.png  GFLOP/s against n for every mbkin kernel variant and CLBlast, both modes
and into --out (default: --in)
    gemm-tables-<tag>.md     the figures as Markdown tables, with the crossover sizes; it shows the
                             charts through paths relative to its own folder
"""
import argparse
import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile

HOST = ["classical", "threads", "eigen", "openblas"]
VARIANTS = ["naive", "rowwise", "tiled", "regblock"]
# the paper's shapes: (op, n, label)
PAPER = [("gemm", 66, "66x66 GEMM"), ("gemv", 66, "inverse x vector (66)"), ("gemm", 132, "132x132 GEMM")]


def load(path):
    """Results of one Google Benchmark JSON file: {(op, backend, n, mode): record}, and its context."""
    if not os.path.exists(path):
        return {}, {}
    with open(path) as f:
        text = f.read()
    try:
        data = json.loads(text)
    except ValueError:
        sys.stderr.write("gemm_report: %s is not complete JSON (a run cut short?); skipped\n" % path)
        return {}, {}
    out = {}
    for b in data.get("benchmarks", []):
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        # Google Benchmark appends real_time, manual_time, iterations:1 and the like
        parts = [p for p in b["name"].split("/") if p not in ("real_time", "manual_time") and ":" not in p]
        if b.get("run_type") == "aggregate":
            parts = [p for p in parts if not p.endswith("_median")]
        rec = {"name": "/".join(parts)}
        if b.get("error_occurred"):
            rec["error"] = b.get("error_message", "error")
        else:
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
            if "us_per_product" in b:
                rec["seconds"] = b["us_per_product"] * 1e-6
            else:
                rec["seconds"] = b["real_time"] * scale
            for k in ("max_rel_err", "newton_iterations_per_step", "newton_iterations"):
                if k in b:
                    rec[k] = b[k]
            rec["label"] = b.get("label", "")
        op = parts[0]
        if op in ("gemm", "gemv"):
            mode = ""
            if parts[-1] in ("resident", "transfer"):
                mode = parts[-1]
                parts = parts[:-1]
            n = int(parts[-1])
            backend = "/".join(parts[1:-1])
            out[(op, backend, n, mode)] = rec
        else:
            out[(op, "/".join(parts[1:]), 0, "")] = rec
    return out, data.get("context", {})


def flops(op, n):
    return 2.0 * n ** 3 if op == "gemm" else 2.0 * n ** 2


def gflops(op, n, rec):
    return flops(op, n) / rec["seconds"] * 1e-9 if rec and "seconds" in rec else None


def fmt_g(v):
    if v is None:
        return ""
    if v >= 1000:
        return "%.2f T" % (v / 1000)
    if v >= 100:
        return "%.0f" % v
    if v >= 10:
        return "%.1f" % v
    if v >= 1:
        return "%.2f" % v
    return "%.3f" % v


def fmt_t(s):
    if s is None:
        return ""
    if s >= 1:
        return "%.2f s" % s
    if s >= 1e-3:
        return "%.2f ms" % (s * 1e3)
    return "%.2f us" % (s * 1e6)


def cell(op, n, rec):
    if rec is None:
        return ""
    if "error" in rec:
        m = re.search(r"predicted ([0-9.]+) s", rec["error"])
        return "skipped (%s s predicted)" % m.group(1) if m else "failed: " + rec["error"][:60]
    return fmt_g(gflops(op, n, rec))


class Results:
    def __init__(self, folder, tag):
        self.tag = tag
        self.cpu, self.cpu_ctx = load(os.path.join(folder, "gemm-cpu-%s.json" % tag))
        self.ocl, self.ocl_ctx = load(os.path.join(folder, "gemm-opencl-%s.json" % tag))
        self.step, self.step_ctx = load(os.path.join(folder, "gemm-backhoe_step-%s.json" % tag))
        self.all = dict(self.cpu)
        self.all.update(self.ocl)
        machine = os.path.join(folder, "gemm-machine-%s.txt" % tag)
        self.machine = open(machine).read().strip() if os.path.exists(machine) else ""
        self.devices = [d for d in ("cpu", "gpu") if any(k[1].startswith("mbkin-" + d) for k in self.ocl)]
        self.sizes = sorted({k[2] for k in self.all if k[0] == "gemm"})

    def get(self, op, backend, n, mode=""):
        r = self.all.get((op, backend, n, mode))
        return r if r and "seconds" in r else None

    def raw(self, op, backend, n, mode=""):
        return self.all.get((op, backend, n, mode))

    def best_variant(self, op, dev, n, mode):
        """The fastest mbkin kernel variant (and its record) on device dev for this shape."""
        if op == "gemv":
            return "gemv", self.get(op, "mbkin-" + dev, n, mode)
        best = (None, None)
        for v in VARIANTS:
            r = self.get(op, "mbkin-%s/%s" % (dev, v), n, mode)
            if r and (best[1] is None or r["seconds"] < best[1]["seconds"]):
                best = (v, r)
        return best

    def series(self):
        """Every backend line of the GFLOP/s chart: (title, op/backend, mode, dashed)."""
        out = [(b, b, "", False) for b in HOST if any(k[1] == b for k in self.cpu)]
        for d in self.devices:
            for m in ("resident", "transfer"):
                out.append(("mbkin-%s regblock (%s)" % (d, m), "mbkin-%s/regblock" % d, m, m == "transfer"))
                if any(k[1] == "clblast-" + d for k in self.ocl):
                    out.append(("clblast-%s (%s)" % (d, m), "clblast-" + d, m, m == "transfer"))
        return out

    def paper_backends(self):
        """Bars of the speed-up chart: (title, function (op, n) -> record)."""
        out = [(b, (lambda b: lambda op, n: self.get(op, b, n))(b)) for b in HOST[1:] if any(k[1] == b for k in self.cpu)]
        for d in self.devices:
            for m in ("resident", "transfer"):
                out.append(("mbkin-%s %s" % (d, m), (lambda d, m: lambda op, n: self.best_variant(op, d, n, m)[1])(d, m)))
                if any(k[1] == "clblast-" + d for k in self.ocl):
                    out.append(("clblast-%s %s" % (d, m), (lambda d, m: lambda op, n: self.get(op, "clblast-" + d, n, m))(d, m)))
        return out

    def crossover(self, fast, slow):
        """The smallest n from which `fast` beats `slow` at every measured larger n, or None."""
        ns = [n for n in self.sizes if fast(n) and slow(n)]
        win = None
        for n in reversed(ns):
            if fast(n)["seconds"] < slow(n)["seconds"]:
                win = n
            else:
                break
        return win, ns


def gnuplot(script):
    subprocess.run(["gnuplot"], input=script.encode(), check=True)


def chart_gflops(r, out, tmp):
    lines, plots = [], []
    for i, (title, backend, mode, dashed) in enumerate(r.series()):
        path = os.path.join(tmp, "g%d.dat" % i)
        with open(path, "w") as f:
            for n in r.sizes:
                rec = r.get("gemm", backend, n, mode)
                if rec:
                    f.write("%d %g\n" % (n, gflops("gemm", n, rec)))
        if os.path.getsize(path):
            plots.append("'%s' using 1:2 with linespoints lw 2 pt %d dt %d title '%s'" % (path, 5 + i % 8, 2 if dashed else 1, title))
    if not plots:
        return None
    png = os.path.join(out, "gemm-gflops-%s.png" % r.tag)
    gnuplot("""set terminal pngcairo size 1100,700 noenhanced font ',11'
set output '%s'
set logscale xy
set xlabel 'n (square n x n times n x n, double precision)'
set ylabel 'GFLOP/s (2 n^3 / time per product)'
set title 'GEMM throughput per backend, machine tag %s (dashed: OpenCL with transfers)'
set key outside right top
set grid
set xtics (8,16,32,64,132,256,512,1024,2048,4096)
plot %s
""" % (png, r.tag, ", ".join(plots)))
    return png


def chart_variants(r, out, tmp):
    plots = []
    i = 0
    for d in r.devices:
        for b in ["mbkin-%s/%s" % (d, v) for v in VARIANTS] + ["clblast-" + d]:
            for m in ("resident", "transfer"):
                path = os.path.join(tmp, "v%d.dat" % i)
                with open(path, "w") as f:
                    for n in r.sizes:
                        rec = r.get("gemm", b, n, m)
                        if rec:
                            f.write("%d %g\n" % (n, gflops("gemm", n, rec)))
                if os.path.getsize(path):
                    plots.append("'%s' using 1:2 with linespoints lw 2 pt %d dt %d lc %d title '%s (%s)'" %
                                 (path, 5 + i % 8, 2 if m == "transfer" else 1, 1 + i // 2, b, m))
                i += 1
    if not plots:
        return None
    png = os.path.join(out, "gemm-variants-%s.png" % r.tag)
    gnuplot("""set terminal pngcairo size 1100,750 noenhanced font ',11'
set output '%s'
set logscale xy
set xlabel 'n'
set ylabel 'GFLOP/s'
set title 'mbkin OpenCL kernel variants and CLBlast, machine tag %s (solid: resident, dashed: with transfers)'
set key outside right top
set grid
set xtics (8,16,32,64,132,256,512,1024,2048,4096)
plot %s
""" % (png, r.tag, ", ".join(plots)))
    return png


def chart_speedup(r, out, tmp):
    bars = r.paper_backends()
    path = os.path.join(tmp, "s.dat")
    with open(path, "w") as f:
        f.write("shape " + " ".join('"%s"' % t for t, _ in bars) + "\n")
        for op, n, label in PAPER:
            base = r.get(op, "classical", n)
            row = ['"%s"' % label]
            for _, fn in bars:
                rec = fn(op, n)
                row.append("%g" % (base["seconds"] / rec["seconds"]) if base and rec else "NaN")
            f.write(" ".join(row) + "\n")
    png = os.path.join(out, "gemm-speedup-%s.png" % r.tag)
    cols = ", ".join("'%s' using %d:xtic(1) title columnhead(%d)" % (path, i + 2, i + 2) for i in range(len(bars)))
    gnuplot("""set terminal pngcairo size 1100,650 noenhanced font ',11'
set output '%s'
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set boxwidth 0.9
set logscale y
set yrange [0.005:*]
set grid ytics
set ylabel 'speed-up over the classical loop (time ratio, log scale)'
set title 'The paper''s shapes, machine tag %s (mbkin: fastest kernel variant; 1 = classical loop)'
set key outside right top
set arrow from graph 0, first 1 to graph 1, first 1 nohead dt 2 lw 2
plot %s
""" % (png, r.tag, cols))
    return png


def tables(r, charts, folder):
    L = ["# GEMM benchmarks, machine tag `%s`" % r.tag, ""]
    if r.machine:
        L += ["```", r.machine, "```", ""]
    ctx = r.cpu_ctx
    for k in ("compiled for", "eigen SIMD", "openblas corename", "openblas config", "openblas threads", "threads backend workers"):
        if k in ctx:
            L.append("- %s: %s" % (k, ctx[k]))
    for k, v in sorted(r.ocl_ctx.items()):
        if k.startswith("mbkin-"):
            L.append("- %s: %s" % (k, v))
    if "num_cpus" in ctx:
        L.append("- Google Benchmark: %s CPUs at %s MHz, load average %s" % (ctx["num_cpus"], ctx.get("mhz_per_cpu"), ctx.get("load_avg")))
    L.append("")
    for c in charts:
        if c:
            L += ["![%s](%s)" % (os.path.basename(c), os.path.relpath(c, folder)), ""]

    # the paper's shapes
    L += ["## The paper's shapes: time per product and speed-up over the classical loop", ""]
    heads = ["backend"] + ["%s" % label for _, _, label in PAPER]
    L += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    rows = [("classical", lambda op, n: r.get(op, "classical", n))] + r.paper_backends()
    for title, fn in rows:
        cells = [title]
        for op, n, _ in PAPER:
            rec, base = fn(op, n), r.get(op, "classical", n)
            if rec:
                c = fmt_t(rec["seconds"])
                if base:
                    c += " (%.2fx)" % (base["seconds"] / rec["seconds"])
                if title.startswith("mbkin") and op == "gemm":
                    d, m = title.split()[0][6:], title.split()[1]
                    c += " " + r.best_variant(op, d, n, m)[0]
                cells.append(c)
            else:
                cells.append("")
        L.append("| " + " | ".join(cells) + " |")
    L.append("")

    # GFLOP/s on the host
    host = [b for b in HOST if any(k[1] == b for k in r.cpu)]
    if host:
        L += ["## GEMM on the host CPU, GFLOP/s", "", "| n | " + " | ".join(host) + " |", "|---|" + "---|" * len(host)]
        for n in r.sizes:
            L.append("| %d | " % n + " | ".join(cell("gemm", n, r.raw("gemm", b, n)) for b in host) + " |")
        L.append("")
    for d in r.devices:
        cols = [("mbkin-%s/%s" % (d, v), "resident") for v in VARIANTS]
        if any(k[1] == "clblast-" + d for k in r.ocl):
            cols.append(("clblast-" + d, "resident"))
        cols.append(("mbkin-%s/regblock" % d, "transfer"))
        if any(k[1] == "clblast-" + d for k in r.ocl):
            cols.append(("clblast-" + d, "transfer"))
        L += ["## GEMM through OpenCL on the %s device, GFLOP/s" % d.upper(), ""]
        L += ["| n | " + " | ".join("%s %s" % (b.split("/")[-1] if "/" in b else b, m) for b, m in cols) + " | regblock / CLBlast (resident) |",
              "|---|" + "---|" * (len(cols) + 1)]
        for n in r.sizes:
            a, c = r.get("gemm", "mbkin-%s/regblock" % d, n, "resident"), r.get("gemm", "clblast-" + d, n, "resident")
            ratio = "%.2f" % (c["seconds"] / a["seconds"]) if a and c else ""
            L.append("| %d | " % n + " | ".join(cell("gemm", n, r.raw("gemm", b, n, m)) for b, m in cols) + " | %s |" % ratio)
        L.append("")

    # GEMV 66
    L += ["## GEMV (inverse x vector), time per product", "", "| backend | mode | n | time | GFLOP/s |", "|---|---|---|---|---|"]
    for (op, b, n, m), rec in sorted(r.all.items()):
        if op == "gemv":
            L.append("| %s | %s | %d | %s | %s |" % (b, m or "host", n, fmt_t(rec.get("seconds")) or cell(op, n, rec), cell(op, n, rec)))
    for (op, b, n, m), rec in sorted(r.ocl.items()):
        if op == "applyInverse" and "seconds" in rec:
            where = "EigenPolicy on the host" if b.startswith("eigen") else "J^-1 kept on the device, b there, x back"
            L.append("| %s (policy applyInverse: %s) | policy | 66 | %s | |" % (b, where, fmt_t(rec["seconds"])))
    L.append("")

    # crossovers
    L += ["## Crossover sizes (GEMM, the smallest n from which the first wins at every larger measured n)", ""]
    pairs = []
    eig = lambda n: r.get("gemm", "eigen", n)
    cla = lambda n: r.get("gemm", "classical", n)
    for d in r.devices:
        for m in ("resident", "transfer"):
            pairs.append(("mbkin-%s regblock (%s) vs eigen" % (d, m), (lambda d, m: lambda n: r.get("gemm", "mbkin-%s/regblock" % d, n, m))(d, m), eig))
            pairs.append(("mbkin-%s regblock (%s) vs classical" % (d, m), (lambda d, m: lambda n: r.get("gemm", "mbkin-%s/regblock" % d, n, m))(d, m), cla))
            pairs.append(("clblast-%s (%s) vs eigen" % (d, m), (lambda d, m: lambda n: r.get("gemm", "clblast-" + d, n, m))(d, m), eig))
    pairs.append(("threads vs classical", lambda n: r.get("gemm", "threads", n), cla))
    pairs.append(("openblas vs eigen", lambda n: r.get("gemm", "openblas", n), eig))
    for title, fast, slow in pairs:
        win, ns = r.crossover(fast, slow)
        if not ns:
            continue
        if win is None:
            L.append("- %s: never (n = %d..%d)" % (title, ns[0], ns[-1]))
        elif win == ns[0]:
            L.append("- %s: wins at every n measured (%d..%d)" % (title, ns[0], ns[-1]))
        else:
            L.append("- %s: from n = %d (measured %d..%d)" % (title, win, ns[0], ns[-1]))
    L.append("")

    # the kinematic step in context
    if r.step:
        L += ["## In context: the backhoe (`backhoe_step`)", "", "| benchmark | time | Newton iterations |", "|---|---|---|"]
        for (op, b, _, _), rec in sorted(r.step.items()):
            it = rec.get("newton_iterations_per_step", rec.get("newton_iterations", ""))
            L.append("| %s/%s | %s | %s |" % (op, b, fmt_t(rec.get("seconds")) or rec.get("error", ""), ("%.2f" % it) if it != "" else ""))
        L.append("")
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--in", dest="inp", required=True)
    ap.add_argument("--out")
    ap.add_argument("--charts")
    ap.add_argument("--tag")
    a = ap.parse_args()
    out = a.out or a.inp
    charts_dir = a.charts or out
    os.makedirs(out, exist_ok=True)
    os.makedirs(charts_dir, exist_ok=True)
    tags = [a.tag] if a.tag else sorted({re.sub(r"^gemm-(cpu|opencl)-(.*)\.json$", r"\2", os.path.basename(p))
                                         for p in glob.glob(os.path.join(a.inp, "gemm-cpu-*.json")) +
                                         glob.glob(os.path.join(a.inp, "gemm-opencl-*.json"))})
    if not tags:
        sys.exit("gemm_report: no gemm-cpu-<tag>.json or gemm-opencl-<tag>.json in " + a.inp)
    for tag in tags:
        r = Results(a.inp, tag)
        if not r.all:
            sys.stderr.write("gemm_report: no results for tag %s\n" % tag)
            continue
        with tempfile.TemporaryDirectory() as tmp:
            charts = [chart_speedup(r, charts_dir, tmp), chart_gflops(r, charts_dir, tmp), chart_variants(r, charts_dir, tmp)]
        md = os.path.join(out, "gemm-tables-%s.md" % tag)
        with open(md, "w") as f:
            f.write(tables(r, charts, out))
        print("gemm_report: " + ", ".join(os.path.basename(p) for p in charts + [md] if p))


if __name__ == "__main__":
    main()

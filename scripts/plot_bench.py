#!/usr/bin/python3
"""Plots of `asapp bench`: convergence curves and maps, as PNG.

Run with Debian's interpreter, /usr/bin/python3, which has python3-matplotlib and python3-numpy
(scripts/install-deps.sh installs them); the `python3` on PATH may be another build without them.

  plot_bench.py curves TRACES.csv --out fig.png [--metrics lifted_gap,gradnorm] [--title T]
      TRACES.csv: columns run,kind,time_s,updates,lifted_cost,gradnorm,lifted_gap (one row per
      trace sample, runs in order). One panel per metric, log y, time on x; asynchronous runs
      solid, synchronous baselines (kind jacobi/rbcd) and runs whose name starts with "rtr" dashed.
  plot_bench.py map POSES.csv EDGES.csv --out map.png [--title T]
      POSES.csv: robot,x,y,z (one row per pose, index order); EDGES.csv: i,j,inter (pose rows).
      Each robot's trajectory in its own colour, inter-robot loop closures black dashed; 3D graphs
      (any z != 0) on 3D axes.
  plot_bench.py check fig.png
      Reads fig.png.json (written next to every PNG: series -> colour, axes boxes in pixels) and
      exits 1 unless every series' colour has pixels inside the axes (legends are outside them).
"""
import argparse
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
           "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"]
LABELS = {"lifted_gap": "optimality gap f(X) - f*", "gradnorm": "Riemannian gradient norm",
          "lifted_cost": "cost f(X)"}
DPI = 110


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return math.nan
    return v


def axes_boxes(fig, axes):
    """Pixel boxes (x0, y0, x1, y1; origin top left) of the data areas, slightly inset."""
    fig.canvas.draw()
    height = fig.get_size_inches()[1] * DPI
    boxes = []
    for ax in axes:
        b = ax.get_window_extent()
        boxes.append([int(b.x0) + 2, int(height - b.y1) + 2, int(b.x1) - 2, int(height - b.y0) - 2])
    return boxes


def save(fig, axes, series, out):
    meta = {"series": series, "axes": axes_boxes(fig, axes)}
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    with open(out + ".json", "w") as f:
        json.dump(meta, f, indent=1)


def curves(args):
    rows = read_csv(args.traces)
    runs = []
    data = {}
    kinds = {}
    for r in rows:
        name = r["run"]
        if name not in data:
            runs.append(name)
            data[name] = []
            kinds[name] = r.get("kind", "async")
        data[name].append(r)
    metrics = [m for m in args.metrics.split(",") if m]
    fig, axes = plt.subplots(1, len(metrics), figsize=(6.0 * len(metrics), 4.6), squeeze=False, dpi=DPI)
    axes = list(axes[0])
    series = {}
    for k, name in enumerate(runs):
        colour = PALETTE[k % len(PALETTE)]
        series[name] = colour
        dashed = kinds[name] in ("jacobi", "rbcd") or name.startswith("rtr")
        t = np.array([number(r["time_s"]) for r in data[name]])
        for ax, m in zip(axes, metrics):
            y = np.array([number(r.get(m, "")) for r in data[name]])
            y = np.where(y > 0, y, np.nan)
            ax.plot(t, y, color=colour, linestyle="--" if dashed else "-", linewidth=2.0, label=name)
    for ax, m in zip(axes, metrics):
        ax.set_yscale("log")
        ax.set_xlabel(args.xlabel)
        ax.set_ylabel(LABELS.get(m, m))
        ax.grid(True, which="both", alpha=0.3)
    if args.title:
        fig.suptitle(args.title)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), frameon=False)
    rows_of_legend = (len(labels) + 3) // 4
    fig.tight_layout(rect=(0, 0.07 * rows_of_legend, 1, 0.95 if args.title else 1))
    save(fig, axes, series, args.out)


def map_plot(args):
    poses = read_csv(args.poses)
    edges = read_csv(args.edges)
    xyz = np.array([[number(p["x"]), number(p["y"]), number(p["z"])] for p in poses])
    robot = np.array([int(p["robot"]) for p in poses])
    three_d = bool(np.any(np.abs(xyz[:, 2]) > 1e-9))
    fig = plt.figure(figsize=(7.5, 6.5), dpi=DPI)
    ax = fig.add_subplot(111, projection="3d" if three_d else None)
    series = {}
    dims = 3 if three_d else 2
    for e in edges:
        if e["inter"] != "1":
            continue
        i, j = int(e["i"]), int(e["j"])
        seg = xyz[[i, j], :dims].T
        ax.plot(*seg, color="black", linestyle="--", linewidth=0.7)
    for r in sorted(set(robot.tolist())):
        colour = PALETTE[r % len(PALETTE)]
        series["robot %d" % r] = colour
        pts = xyz[robot == r, :dims].T
        ax.plot(*pts, color=colour, linewidth=1.6, label="robot %d" % r)
    if not three_d:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if three_d:
        ax.set_zlabel("z [m]")
    if args.title:
        ax.set_title(args.title)
    fig.legend(loc="lower center", ncol=min(len(series), 5), frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    save(fig, [ax], series, args.out)


def check(args):
    with open(args.png + ".json") as f:
        meta = json.load(f)
    img = plt.imread(args.png)[:, :, :3]
    ok = True
    for name, colour in meta["series"].items():
        rgb = np.array([int(colour[k:k + 2], 16) / 255.0 for k in (1, 3, 5)])
        count = 0
        for x0, y0, x1, y1 in meta["axes"]:
            patch = img[max(y0, 0):y1, max(x0, 0):x1]
            count += int(np.sum(np.all(np.abs(patch - rgb) < 4.0 / 255.0, axis=2)))
        print("%s %s %d pixels" % (name, colour, count))
        ok = ok and count >= args.min_pixels
    return 0 if ok else 1


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("curves")
    c.add_argument("traces")
    c.add_argument("--out", required=True)
    c.add_argument("--metrics", default="lifted_gap,gradnorm")
    c.add_argument("--title", default="")
    c.add_argument("--xlabel", default="time [s] (virtual, sim executor)")
    m = sub.add_parser("map")
    m.add_argument("poses")
    m.add_argument("edges")
    m.add_argument("--out", required=True)
    m.add_argument("--title", default="")
    k = sub.add_parser("check")
    k.add_argument("png")
    k.add_argument("--min-pixels", type=int, default=20)
    args = p.parse_args()
    if args.command == "curves":
        curves(args)
    elif args.command == "map":
        map_plot(args)
    else:
        return check(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())

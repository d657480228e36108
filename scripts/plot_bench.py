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
  plot_bench.py scale SUMMARY.csv --out scale.png [--metric time_1e-2_s] [--title T]
      SUMMARY.csv: scale_summary.csv of `asapp bench scale` (graph,poses,transport,robots and the
      metric column; empty = not reached). Left: the metric against poses, one line per transport and
      team size; right: against robots, one line per graph (threads solid, sim dashed). Log axes.
  plot_bench.py outliers SUMMARY.csv --out outliers.png [--title T]
      SUMMARY.csv: outliers_summary.csv of `asapp bench outliers` (graph,fraction,method,
      translation_rmse_m,recall; medians over seeds, empty = no value). One row of panels per graph:
      left the translation RMSE against the planted share p (symlog y, so 0 shows), right the recall
      of the planted edges against p; one line per method, the same colour in every row.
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
import matplotlib.lines  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
           "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"]
# Lines of the right panel of `scale` (one per graph), distinct from PALETTE's (one per team).
GRAPH_PALETTE = ["#393b79", "#e6550d", "#637939", "#843c39", "#7b4173", "#3182bd", "#8c6d31", "#31a354",
                 "#756bb1", "#636363"]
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


def scale(args):
    rows = [r for r in read_csv(args.summary) if number(r.get(args.metric)) > 0]
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.8), squeeze=False, dpi=DPI)
    axes = list(axes[0])
    series = {}
    teams = []
    for r in rows:
        key = (r["transport"], int(r["robots"]))
        if key not in teams:
            teams.append(key)
    teams.sort(key=lambda k: (k[0] != "threads", k[1]))
    for k, (transport, robots) in enumerate(teams):
        pts = sorted((int(r["poses"]), number(r[args.metric])) for r in rows
                     if r["transport"] == transport and int(r["robots"]) == robots)
        name = "%s %d robots" % (transport, robots)
        colour = PALETTE[k % len(PALETTE)]
        series[name] = colour
        axes[0].plot([p for p, _ in pts], [t for _, t in pts], color=colour, marker="o", markersize=7,
                     linestyle="-" if transport == "threads" else "--", linewidth=2.0, label=name)
    graphs = []
    for r in rows:
        if r["graph"] not in graphs:
            graphs.append(r["graph"])
    for k, g in enumerate(graphs):
        colour = GRAPH_PALETTE[k % len(GRAPH_PALETTE)]
        series[g] = colour
        labelled = False
        for transport, style in (("threads", "-"), ("sim", "--")):
            pts = sorted((int(r["robots"]), number(r[args.metric])) for r in rows
                         if r["graph"] == g and r["transport"] == transport)
            if pts:
                axes[1].plot([p for p, _ in pts], [t for _, t in pts], color=colour, marker="o", markersize=7,
                             linestyle=style, linewidth=2.0, label=None if labelled else g)
                labelled = True
    ylabel = args.metric.replace("time_", "time to gradnorm ").replace("_s", " [s]")
    for ax, xlabel, base in zip(axes, ("poses", "robots (threads solid, sim dashed)"), (10, 2)):
        ax.set_xscale("log", base=base)
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel + " (threads wall, sim virtual)")
        ax.grid(True, which="both", alpha=0.3)
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=4, frameon=False, fontsize=8)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout(rect=(0, 0, 1, 0.95 if args.title else 1))
    save(fig, axes, series, args.out)


def outliers(args):
    rows = read_csv(args.summary)
    graphs, methods = [], []
    for r in rows:
        if r["graph"] not in graphs:
            graphs.append(r["graph"])
        if r["method"] not in methods:
            methods.append(r["method"])
    colour_of = {m: PALETTE[k % len(PALETTE)] for k, m in enumerate(methods)}
    fig, grid = plt.subplots(len(graphs), 2, figsize=(11.0, 3.4 * len(graphs) + 0.8), squeeze=False, dpi=DPI)
    series = {}
    for row_axes, g in zip(grid, graphs):
        for ax, metric in zip(row_axes, ("translation_rmse_m", "recall")):
            for m in methods:
                pts = sorted((100.0 * number(r["fraction"]), number(r.get(metric))) for r in rows
                             if r["graph"] == g and r["method"] == m)
                pts = [(x, y) for x, y in pts if math.isfinite(y)]
                if not pts:
                    continue
                series[m] = colour_of[m]
                ax.plot([x for x, _ in pts], [y for _, y in pts], color=colour_of[m], marker="o", markersize=7,
                        linewidth=2.0, label=m)
            ax.set_xlabel("planted outliers p [% of loop closures]")
            ax.grid(True, which="both", alpha=0.3)
        xs = [100.0 * number(r["fraction"]) for r in rows if r["graph"] == g]
        pad = max(2.0, 0.04 * (max(xs) - min(xs)))
        for ax in row_axes:
            ax.set_xlim(min(xs) - pad, max(xs) + pad)
        values = [number(r["translation_rmse_m"]) for r in rows if r["graph"] == g]
        top = max([v for v in values if math.isfinite(v) and v > 0] or [1.0])
        linthresh = max(top * 1e-3, 1e-12)
        row_axes[0].set_yscale("symlog", linthresh=linthresh)
        row_axes[0].set_ylim(bottom=-0.3 * linthresh, top=top * 2.0)  # room for points at 0
        row_axes[0].set_ylabel("translation RMSE [input units]")
        row_axes[0].set_title(g + ": trajectory vs. outlier-free optimum", fontsize=10)
        row_axes[1].set_ylim(-0.03, 1.05)
        row_axes[1].set_ylabel("recall of planted edges")
        row_axes[1].set_title(g + ": planted edges rejected", fontsize=10)
    handles = [matplotlib.lines.Line2D([], [], color=colour_of[m], marker="o", linewidth=2.0) for m in methods]
    labels = [m if m in series else m + " (no data)" for m in methods]
    fig.legend(handles, labels, loc="lower center", ncol=max(len(methods), 1), frameon=False)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout(rect=(0, 0.5 / (3.4 * len(graphs) + 0.8), 1, 0.97 if args.title else 1))
    save(fig, [ax for row_axes in grid for ax in row_axes], series, args.out)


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
    s = sub.add_parser("scale")
    s.add_argument("summary")
    s.add_argument("--out", required=True)
    s.add_argument("--metric", default="time_1e-2_s")
    s.add_argument("--title", default="")
    o = sub.add_parser("outliers")
    o.add_argument("summary")
    o.add_argument("--out", required=True)
    o.add_argument("--title", default="")
    k = sub.add_parser("check")
    k.add_argument("png")
    k.add_argument("--min-pixels", type=int, default=20)
    args = p.parse_args()
    if args.command == "curves":
        curves(args)
    elif args.command == "map":
        map_plot(args)
    elif args.command == "scale":
        scale(args)
    elif args.command == "outliers":
        outliers(args)
    else:
        return check(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())

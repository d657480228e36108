#!/usr/bin/env python3
"""GTSAM's GNC-TLS (GncOptimizer over Levenberg-Marquardt) on a g2o pose graph: the optional peer
of `asapp bench outliers --methods gtsam-gnc` (docs/RESULTS.md "Outliers"). Not part of the build:
it needs the gtsam Python package (pip install gtsam); without it it exits 2 saying so.

  gtsam-gnc-peer.py GRAPH --out DIR [--probability P]

Writes DIR/solution.g2o (the estimate's vertices), DIR/outliers.csv (i,j,owner,weight,residual_sq,
inlier per edge, in the file's order, as `asapp solve --robust gnc-tls`) and DIR/summary.json.
What it uses of GTSAM, so that the comparison is fair and stated:
- the start: GTSAM's own initialisation from every edge (lago in 2D, InitializePose3's chordal
  relaxation in 3D), then GncOptimizer's first least-squares solve, as asapp starts from the
  chordal relaxation of every edge;
- odometry edges (j = i + 1) are known inliers, as asapp's default candidates;
- the threshold: GTSAM's chi-square rule at the per-edge probability 0.99^(1/m) (m robust edges),
  the family-wise rule of asapp's default, but on GTSAM's own residual (the factor's whitened
  error with the geodesic rotation error), not asapp's chordal one;
- a prior on the first pose fixes the gauge (a known inlier; not an edge of the file).
Exit codes: 0 done, 1 GTSAM failed, 2 bad input or gtsam missing.
"""
import argparse
import json
import os
import sys
import time


def fail(code, message):
    print("gtsam-gnc-peer: " + message, file=sys.stderr)
    sys.exit(code)


def read_edges(path):
    """(i, j) of every EDGE line, in order, and whether the graph is 3D."""
    edges, three_d = [], None
    with open(path) as f:
        for n, line in enumerate(f, 1):
            fields = line.split()
            if not fields or not fields[0].startswith("EDGE"):
                continue
            if fields[0] not in ("EDGE_SE2", "EDGE_SE3:QUAT"):
                fail(2, "%s:%d: unsupported edge type %s" % (path, n, fields[0]))
            is3d = fields[0] == "EDGE_SE3:QUAT"
            if three_d is not None and is3d != three_d:
                fail(2, "%s:%d: mixed 2D and 3D edges" % (path, n))
            three_d = is3d
            try:
                edges.append((int(fields[1]), int(fields[2])))
            except (IndexError, ValueError):
                fail(2, "%s:%d: expected two vertex ids" % (path, n))
    if not edges:
        fail(2, path + ": no edges")
    return edges, three_d


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("graph")
    ap.add_argument("--out", required=True)
    ap.add_argument("--probability", type=float, default=0.99,
                    help="family-wise probability that a graph of inliers keeps every edge (default 0.99)")
    a = ap.parse_args()
    try:
        import gtsam
    except ImportError:
        fail(2, "needs the gtsam Python package (pip install gtsam), not found for " + sys.executable)
    if not os.path.isfile(a.graph):
        fail(2, "no such file: " + a.graph)
    if not 0.0 < a.probability < 1.0:
        fail(2, "--probability must be in (0, 1)")
    edges, three_d = read_edges(a.graph)
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    graph, initial = gtsam.readG2o(a.graph, three_d)
    if graph.size() != len(edges):
        fail(2, "%s: GTSAM read %d factors for %d edges" % (a.graph, graph.size(), len(edges)))
    first = min(min(i, j) for i, j in edges)
    if three_d:
        prior = gtsam.PriorFactorPose3(first, gtsam.Pose3(), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6))
        with_prior = gtsam.NonlinearFactorGraph(graph)
        with_prior.add(prior)
        start = gtsam.InitializePose3.initialize(with_prior)
    else:
        prior = gtsam.PriorFactorPose2(first, gtsam.Pose2(), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6))
        with_prior = gtsam.NonlinearFactorGraph(graph)
        with_prior.add(prior)
        start = gtsam.lago.initialize(with_prior)
    t_init = time.time() - t0
    known = [k for k, (i, j) in enumerate(edges) if j == i + 1] + [len(edges)]  # odometry and the prior
    robust = len(edges) + 1 - len(known)
    params = gtsam.GncLMParams(gtsam.LevenbergMarquardtParams())
    params.setLossType(gtsam.GncLossType.TLS)
    params.setKnownInliers(known)
    optimizer = gtsam.GncLMOptimizer(with_prior, start, params)
    per_edge = a.probability ** (1.0 / max(1, robust))
    optimizer.setInlierCostThresholdsAtProbability(per_edge)
    t1 = time.time()
    try:
        result = optimizer.optimize()
    except RuntimeError as e:
        fail(1, "GTSAM failed: %s" % e)
    t_opt = time.time() - t1
    weights = optimizer.getWeights()
    with open(os.path.join(a.out, "solution.g2o"), "w") as f:
        for key in sorted(result.keys()):
            if three_d:
                p = result.atPose3(key)
                t, q = p.translation(), p.rotation().toQuaternion()
                f.write("VERTEX_SE3:QUAT %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n" %
                        (key, t[0], t[1], t[2], q.x(), q.y(), q.z(), q.w()))
            else:
                p = result.atPose2(key)
                f.write("VERTEX_SE2 %d %.17g %.17g %.17g\n" % (key, p.x(), p.y(), p.theta()))
    rejected = 0
    with open(os.path.join(a.out, "outliers.csv"), "w") as f:
        f.write("i,j,owner,weight,residual_sq,inlier\n")
        for k, (i, j) in enumerate(edges):
            w = float(weights[k])
            r2 = 2.0 * graph.at(k).error(result)  # the whitened squared residual
            inlier = 1 if w >= 0.5 else 0
            rejected += 1 - inlier
            f.write("%d,%d,0,%.12g,%.12g,%d\n" % (i, j, w, r2, inlier))
    summary = {
        "termination": "converged",
        "robust": "gtsam-gnc-tls",
        "edges_rejected": rejected,
        "gnc_threshold_cost": list(optimizer.getInlierCostThresholds())[0],
        "cost": 2.0 * graph.error(result),
        "seconds": {"init": t_init, "optimize": t_opt},
        "gtsam_version": getattr(gtsam, "__version__", "unknown"),
    }
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    print("gtsam-gnc-peer: %d of %d edges rejected, %.2f s" % (rejected, len(edges), t_init + t_opt))


if __name__ == "__main__":
    main()

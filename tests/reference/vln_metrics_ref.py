#!/usr/bin/env python3
"""Independent reference implementation of the VLN episode metrics (stdlib only).

Written from spec/VLN-FORMATS.md (§1.4 graph, §3 formats, §4 goal metrics, §5 path fidelity)
and the definitions in bridge/metrics/metrics.h, not from the C++ code, so that the two can be compared.

Graph (§1.4): one node per record of <scan>_connectivity.json. Edge (i, j) iff included[i],
unobstructed[i][j] and included[j]; weight = 3-D euclidean distance of the pose translations
pose[3], pose[7], pose[11] as float64. Isolated included nodes (and excluded ones) are kept as
nodes that are at distance +inf from every other node (§8.6).

Metrics, with R = (r_1..r_m) the reference, s = r_1, g = r_m, P = (p_1..p_n) the prediction,
d the Dijkstra distance and d_th = 3 m:
  trajectory_length  sum over consecutive pairs: 0 for a repeat, the edge weight for an edge,
                     d for a non-adjacent pair
  navigation_error   d(p_n, g)            oracle_error   min_k d(p_k, g)
  success            NE < d_th            oracle_success OE < d_th
  spl                success * L* / max(TL, L*), L* = d(s, g)
  spl_ref_length     success * L_R / max(TL, L_R, 0.01), L_R = PL(R)
  ndtw               exp(-DTW / (m * d_th))         sdtw   success * ndtw
  cls                PC * LS                        steps  n - 1
With --collapse-repeats consecutive repeats of P are removed before steps/ndtw/sdtw/cls.

Degenerate cases (a reference that crosses components, so L*, L_R or PL(R) is infinite) are
resolved as the C++ header documents: a ratio x / max(y, x) is 1 whenever y <= x (this covers
0/0 and inf/inf), LS is 1 when EPL == PL(P) (0 == 0 or inf == inf), LS is 1/2 (its limit) when
EPL is infinite and PL(P) finite, and CLS is 0 when PC is 0.

Usage:
  vln_metrics_ref.py --connectivity DIR --episodes FILE [FILE...] --predictions FILE
                     --out OUT.jsonl [--collapse-repeats]
  vln_metrics_ref.py --self-test     (the R4R doctests of spec §5.1/§5.2 on the 4x3 grid)
Output: one JSON object per line per prediction, in the order of the predictions file, with the
keys of FIELDS below; infinite values are written as null.
"""

import argparse
import heapq
import json
import math
import os
import sys

SUCCESS_DISTANCE_M = 3.0
INF = math.inf

FIELDS = ("instr_id", "trajectory_length", "navigation_error", "oracle_error", "success",
          "oracle_success", "spl", "spl_ref_length", "ndtw", "sdtw", "cls", "steps")


class Graph:
    """One scan's evaluation graph with lazily computed single-source Dijkstra rows."""

    def __init__(self, scan, records):
        self.scan = scan
        self.ids = [r["image_id"] for r in records]
        self.index = {vp: i for i, vp in enumerate(self.ids)}
        if len(self.index) != len(self.ids):
            raise ValueError(f"{scan}: duplicate image_id")
        self.pos = [(float(r["pose"][3]), float(r["pose"][7]), float(r["pose"][11]))
                    for r in records]
        n = len(records)
        self.adj = [dict() for _ in range(n)]  # node -> {neighbour: weight}
        for i, r in enumerate(records):
            if not r["included"]:
                continue
            for j, free in enumerate(r["unobstructed"]):
                if free and j != i and records[j]["included"]:
                    w = self.euclid(i, j)
                    self.adj[i][j] = w
                    self.adj[j][i] = w
        self._rows = {}

    def euclid(self, i, j):
        (x1, y1, z1), (x2, y2, z2) = self.pos[i], self.pos[j]
        return math.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2 + (z1 - z2) ** 2)

    def row(self, src):
        """Dijkstra distances from src: a dict node -> distance (missing = unreachable)."""
        dist = self._rows.get(src)
        if dist is not None:
            return dist
        dist = {src: 0.0}
        done = set()
        heap = [(0.0, src)]
        while heap:
            du, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            for v, w in self.adj[u].items():
                nd = du + w
                if nd < dist.get(v, INF):
                    dist[v] = nd
                    heapq.heappush(heap, (nd, v))
        self._rows[src] = dist
        return dist

    def d(self, a, b):
        if a == b:
            return 0.0
        return self.row(a).get(b, INF)

    def node(self, vp, where):
        try:
            return self.index[vp]
        except KeyError:
            raise ValueError(f"{where}: viewpoint {vp!r} is not in scan {self.scan}") from None


def load_connectivity(directory, scans=None):
    """All graphs of a connectivity folder (scans.txt + <scan>_connectivity.json)."""
    with open(os.path.join(directory, "scans.txt")) as f:
        listed = f.read().split()
    graphs = {}
    for scan in listed:
        if scans is not None and scan not in scans:
            continue
        with open(os.path.join(directory, f"{scan}_connectivity.json")) as f:
            graphs[scan] = Graph(scan, json.load(f))
    return graphs


# ---------------------------------------------------------------------------------------------
# Metrics, on lists of node indices of one Graph.

def path_length(g, path):
    """PL(X): 0 for a repeat, the edge weight for an edge, the geodesic otherwise."""
    total = 0.0
    for a, b in zip(path, path[1:]):
        if a == b:
            continue
        w = g.adj[a].get(b)
        total += w if w is not None else g.d(a, b)
    return total


def dtw(g, pred, ref):
    """D(n, m) of the full (n+1) x (m+1) DP table with geodesic matching costs."""
    n, m = len(pred), len(ref)
    table = [[INF] * (m + 1) for _ in range(n + 1)]
    table[0][0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost = g.d(pred[i - 1], ref[j - 1])
            best = min(table[i - 1][j], table[i][j - 1], table[i - 1][j - 1])
            table[i][j] = cost + best
    return table[n][m]


def ndtw(g, pred, ref, d_th=SUCCESS_DISTANCE_M):
    return math.exp(-dtw(g, pred, ref) / (len(ref) * d_th))


def ratio_or_one(num, den):
    """num / den where den = max(..., num): 1 when den == num (also 0/0 and inf/inf)."""
    if den == num:
        return 1.0
    return num / den


def cls(g, pred, ref, d_th=SUCCESS_DISTANCE_M):
    pc = sum(math.exp(-min(g.d(r, p) for p in pred) / d_th) for r in ref) / len(ref)
    if pc == 0.0:
        return 0.0
    epl = pc * path_length(g, ref)
    plp = path_length(g, pred)
    if epl == plp:
        ls = 1.0
    elif math.isinf(epl):
        ls = 0.5  # the limit of EPL / (EPL + |EPL - PL(P)|) for finite PL(P)
    else:
        ls = epl / (epl + abs(epl - plp))
    return pc * ls


def collapse_repeats(path):
    out = []
    for v in path:
        if not out or out[-1] != v:
            out.append(v)
    return out


def score_episode(g, ref, pred, collapse=False, d_th=SUCCESS_DISTANCE_M):
    if not ref or not pred:
        raise ValueError("empty reference or prediction")
    goal = ref[-1]
    tl = path_length(g, pred)
    ne = g.d(pred[-1], goal)
    oe = min(g.d(p, goal) for p in pred)
    success = 1.0 if ne < d_th else 0.0
    oracle_success = 1.0 if oe < d_th else 0.0
    l_star = g.d(ref[0], goal)
    l_ref = path_length(g, ref)
    spl = success * ratio_or_one(l_star, max(tl, l_star)) if success else 0.0
    spl_ref = success * ratio_or_one(l_ref, max(tl, l_ref, 0.01)) if success else 0.0
    p = collapse_repeats(pred) if collapse else pred
    nd = ndtw(g, p, ref, d_th)
    return {
        "trajectory_length": tl,
        "navigation_error": ne,
        "oracle_error": oe,
        "success": success,
        "oracle_success": oracle_success,
        "spl": spl,
        "spl_ref_length": spl_ref,
        "ndtw": nd,
        "sdtw": success * nd,
        "cls": cls(g, p, ref, d_th),
        "steps": len(p) - 1,
    }


# ---------------------------------------------------------------------------------------------
# Files.

def load_episodes(paths):
    """instr_id -> (scan, reference viewpoint ids), from R2R episode files (§3.1, §3.2)."""
    out = {}
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        for item in data:
            for k in range(len(item["instructions"])):
                instr_id = f"{item['path_id']}_{k}"
                if instr_id in out:
                    raise ValueError(f"{path}: duplicate instr_id {instr_id}")
                out[instr_id] = (item["scan"], list(item["path"]))
    return out


def json_value(v):
    if isinstance(v, float):
        if math.isnan(v):
            raise ValueError("NaN metric")
        if math.isinf(v):
            return None
    return v


def grid4x3():
    """The 4x3 unit grid of the R4R doctests: node (x, y) has index x + 4y."""
    recs = []
    for y in range(3):
        for x in range(4):
            recs.append({"image_id": f"{x + 4 * y:032x}", "included": True,
                         "pose": [1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, 1.5, 0, 0, 0, 1],
                         "unobstructed": [False] * 12})
    for y in range(3):
        for x in range(4):
            i = x + 4 * y
            for j in ([i + 1] if x < 3 else []) + ([i + 4] if y < 2 else []):
                recs[i]["unobstructed"][j] = recs[j]["unobstructed"][i] = True
    return Graph("grid", recs)


def self_test():
    g = grid4x3()

    def nodes(pts):
        return [x + 4 * y for x, y in pts]

    p = nodes([(0, 0), (1, 0), (2, 0), (3, 0)])
    r = nodes([(0, 0), (1, 0), (2, 1), (3, 2)])
    r_ref = nodes([(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (3, 2)])
    p1 = nodes([(0, 0), (0, 1), (1, 1), (2, 1), (3, 1), (3, 2)])
    p2 = nodes([(0, 1), (1, 1), (2, 1), (3, 1)])
    checks = [
        ("dtw", dtw(g, p, r), 3.0),
        ("ndtw", ndtw(g, p, r), 0.77880078307140488),
        ("sdtw", score_episode(g, r, p)["sdtw"], 0.77880078307140488),
        ("sdtw, 2 nodes", score_episode(g, r, p[:2])["sdtw"], 0.0),
        ("cls(R, R)", cls(g, r_ref, r_ref), 1.0),
        ("cls(pred=R_ref, ref=P_1)", cls(g, r_ref, p1), 0.81994915125863865),
        ("cls(pred=R_ref, ref=P_2)", cls(g, r_ref, p2), 0.44197196102702557),
    ]
    failed = 0
    for name, got, want in checks:
        ok = abs(got - want) <= 1e-15
        failed += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {got!r} (expected {want!r})")
    return 1 if failed else 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--connectivity", help="folder with scans.txt and the graphs")
    ap.add_argument("--episodes", nargs="+", help="R2R episode JSON file(s)")
    ap.add_argument("--predictions", help="R2R submission JSON")
    ap.add_argument("--out", help="output JSON Lines file")
    ap.add_argument("--collapse-repeats", action="store_true",
                    help="remove consecutive repeated viewpoints of the prediction first")
    ap.add_argument("--self-test", action="store_true",
                    help="check the R4R doctests (spec §5.1, §5.2) and exit")
    args = ap.parse_args(argv)
    if args.self_test:
        return self_test()
    missing = [f"--{k}" for k in ("connectivity", "episodes", "predictions", "out")
               if not getattr(args, k)]
    if missing:
        ap.error("the following arguments are required: " + ", ".join(missing))

    episodes = load_episodes(args.episodes)
    with open(args.predictions) as f:
        predictions = json.load(f)
    scans = {episodes[p["instr_id"]][0] for p in predictions if p["instr_id"] in episodes}
    graphs = load_connectivity(args.connectivity, scans)

    with open(args.out, "w") as out:
        for item in predictions:
            instr_id = item["instr_id"]
            if instr_id not in episodes:
                raise ValueError(f"{args.predictions}: unknown instr_id {instr_id}")
            scan, ref_ids = episodes[instr_id]
            g = graphs[scan]
            ref = [g.node(vp, f"episode {instr_id}") for vp in ref_ids]
            pred = [g.node(step[0], f"prediction {instr_id}") for step in item["trajectory"]]
            m = score_episode(g, ref, pred, collapse=args.collapse_repeats)
            record = {"instr_id": instr_id}
            record.update({k: json_value(v) for k, v in m.items()})
            out.write(json.dumps(record, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

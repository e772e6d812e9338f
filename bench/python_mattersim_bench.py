#!/usr/bin/env python3
"""Python MatterSim benchmark: makeAction + getState in teleport mode, rendering off, batch 8, a
random walk over the real Matterport3D graphs (all 90 scans of ../shared/data/mp3d-connectivity;
the bundled worlds when it is absent).

    PYTHONPATH=build/python python3 bench/python_mattersim_bench.py [--repeats 5] [--steps 20000]

Reports, as medians over the repeats:
  loop        agent-steps/s of the whole loop (the Python random policy included), the figure to
              compare with MatterSim's own Python loop (about 180 k agent-steps/s measured here);
  calls       microseconds per agent-step inside makeAction + getState (the Python calls only);
  c++         microseconds per agent-step of bridge::GraphSim::makeAction at batch 8 on the same
              kind of walk (build/bin/bench_graph_sim, BM_MakeActionBatch/8), when it is built;
  overhead    calls - c++: what the binding adds per agent-step.
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(SOURCE, "build", "python"))
import MatterSim  # noqa: E402

BATCH = 8


def cpp_us_per_agent_step(build):
    exe = os.path.join(build, "bin", "bench_graph_sim")
    if not os.path.exists(exe):
        return None
    out = subprocess.run([exe, "--benchmark_filter=BM_MakeActionBatch/8$", "--benchmark_format=json",
                          "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true"],
                         check=True, capture_output=True, text=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            return b["real_time"] / BATCH / 1000.0 if b["time_unit"] == "ns" else None
    return None


def run_once(sim, scans, steps, seed):
    rng = random.Random(seed)
    r = rng.random
    sim.newRandomEpisode([rng.choice(scans) for _ in range(BATCH)])
    idx = [0] * BATCH
    dh = [0.0] * BATCH
    de = [0.0] * BATCH
    calls = 0.0
    clock = time.perf_counter
    states = sim.getState()
    t0 = clock()
    for step in range(steps):
        if step % 200 == 199:  # a new random episode every 200 steps, on other scans
            sim.newRandomEpisode([scans[int(r() * len(scans))] for _ in range(BATCH)])
            states = sim.getState()
        for a in range(BATCH):
            idx[a] = int(r() * len(states[a].navigableLocations))
            dh[a] = 0.5 if r() < 0.5 else 0.0
        c0 = clock()
        sim.makeAction(idx, dh, de)
        states = sim.getState()
        calls += clock() - c0
    total = clock() - t0
    return steps * BATCH / total, calls / (steps * BATCH) * 1e6


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--build", default=os.path.join(SOURCE, "build"))
    args = ap.parse_args()
    mp3d = os.path.join(SOURCE, "..", "shared", "data", "mp3d-connectivity")
    path = mp3d if os.path.exists(os.path.join(mp3d, "scans.txt")) else os.path.join(SOURCE, "worlds")
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(path)
    sim.setRenderingEnabled(False)
    sim.setBatchSize(BATCH)
    sim.initialize()
    if path == mp3d:
        scans = open(os.path.join(mp3d, "scans.txt")).read().split()
    else:
        scans = ["house000%d" % i for i in range(1, 6)]
    run_once(sim, scans, 2000, 0)  # warm-up
    loops, calls = [], []
    for k in range(args.repeats):
        l, c = run_once(sim, scans, args.steps, k + 1)
        loops.append(l)
        calls.append(c)
    loop = statistics.median(loops)
    call = statistics.median(calls)
    cpp = cpp_us_per_agent_step(args.build)
    print("graphs: %s (%d scans), batch %d, %d steps x %d repeats" %
          (path, len(scans), BATCH, args.steps, args.repeats))
    print("loop      %.0f agent-steps/s (median; min %.0f, max %.0f)" % (loop, min(loops), max(loops)))
    print("calls     %.3f us per agent-step in makeAction + getState" % call)
    if cpp is not None:
        print("c++       %.3f us per agent-step (GraphSim, BM_MakeActionBatch/8)" % cpp)
        print("overhead  %.3f us per agent-step" % (call - cpp))
    print("vs MatterSim's 180k agent-steps/s: %.2fx" % (loop / 180000.0))


if __name__ == "__main__":
    main()

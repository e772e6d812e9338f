#!/usr/bin/env python3
"""Python MatterSim images benchmark: what state.rgb (and state.depth) cost per state.

A random walk in teleport mode, batch 1, on the bundled worlds (worlds/house0001..0005): each
step a makeAction (a random candidate or a 30 degree turn), then getState(); with images on,
the state's rgb (and depth) is read, which renders it (sim::Renderer, OSMesa llvmpipe). The
same walk with rendering off gives the loop's own cost; the difference is the image's.

    LP_NUM_THREADS=0 taskset -c 0 PYTHONPATH=build/python python3 \\
        bench/python_mattersim_render_bench.py [--repeats 5] [--steps 200]

Reports, per configuration (resolution, depth), medians over the repeats of the CPU time (the
process's: with LP_NUM_THREADS=0 llvmpipe rasterises in the calling thread, so it is the whole
work) and of the wall time per state, and the image's share (minus the loop with rendering
off). The first image of a scan (scene load, upload) is excluded by a warm-up walk.
"""
import argparse
import math
import os
import random
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(SOURCE, "build", "python"))
import MatterSim  # noqa: E402

SCANS = ["house000%d" % i for i in range(1, 6)]


def make_sim(width, height, rendering, depth):
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(os.path.join(SOURCE, "worlds"))
    sim.setRenderingEnabled(rendering)
    sim.setDepthEnabled(depth)
    sim.setDiscretizedViewingAngles(True)
    sim.setCameraResolution(width, height)
    sim.setCameraVFOV(math.radians(60))
    sim.setBatchSize(1)
    sim.initialize()
    return sim


def walk(sim, steps, seed, read_depth):
    """(CPU s, wall s) per state of `steps` steps, a new random episode every 50 steps."""
    rng = random.Random(seed)
    c0, w0 = time.process_time(), time.perf_counter()
    for step in range(steps):
        if step % 50 == 0:
            sim.newRandomEpisode([SCANS[(seed + step // 50) % len(SCANS)]])
        else:
            s = sim.getState()[0]
            n = len(s.navigableLocations)
            move = n > 1 and rng.random() < 0.4
            sim.makeAction([rng.randrange(1, n) if move else 0], [0.0 if move else 1.0], [0.0])
        s = sim.getState()[0]
        rgb = s.rgb
        if rgb is not None:
            memoryview(rgb)
            if read_depth:
                memoryview(s.depth)
    return (time.process_time() - c0) / steps, (time.perf_counter() - w0) / steps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    configs = [(640, 480, False), (640, 480, True), (224, 224, False)]
    base = make_sim(640, 480, False, False)
    walk(base, 100, 0, False)
    base_cpu = statistics.median(walk(base, args.steps, k + 1, False)[0]
                                 for k in range(args.repeats))
    print("worlds/house0001..0005, teleport, batch 1, %d states x %d repeats; "
          "LP_NUM_THREADS=%s" % (args.steps, args.repeats, os.environ.get("LP_NUM_THREADS", "")))
    print("rendering off: %.1f us CPU per state" % (base_cpu * 1e6))
    for width, height, depth in configs:
        sim = make_sim(width, height, True, depth)
        walk(sim, 250, 0, depth)  # every scan's scene loaded and uploaded
        cpu, wall = [], []
        for k in range(args.repeats):
            c, w = walk(sim, args.steps, k + 1, depth)
            cpu.append(c)
            wall.append(w)
        c, w = statistics.median(cpu), statistics.median(wall)
        print("%dx%d %-11s CPU %.2f ms per state (image %.2f ms), wall %.2f ms (min %.2f, max "
              "%.2f)" % (width, height, "rgb+depth" if depth else "rgb", c * 1e3,
                         (c - base_cpu) * 1e3, w * 1e3, min(wall) * 1e3, max(wall) * 1e3))


if __name__ == "__main__":
    main()

"""The agent loop of R2R agents over MatterSim (the R2R EnvBatch setup and its shortest-path
teacher, MS tasks/R2R/env.py), shared by the tests in this folder.

Batch of 8, discretized views, 640x480, vfov 60 degrees, rendering off; the agents move only
through makeAction over navigableLocations, turning the camera by +-30 degree steps until the
next node is in view (|rel_heading| <= 30 degrees and the elevation fixed), as the R2R teacher
does, mixed with random moves and turns so the states wander off shortest paths.
"""
import json
import math
import os
import random
import subprocess
import sys
import tempfile

SOURCE = os.environ.get("NAVBRIDGE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED = os.environ.get("NAVBRIDGE_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
BINARY = os.environ.get("NAVBRIDGE_BINARY_DIR", os.path.join(SOURCE, "build"))
MP3D = os.path.join(SHARED, "data", "mp3d-connectivity")
WORLDS = os.path.join(SOURCE, "worlds")
SKIP = 77  # ctest SKIP_RETURN_CODE

BATCH = 8
# The R2R EnvBatch settings (spec §2.8), and MatterSim's defaults with unrestricted navigation.
CONFIG = {"batch_size": BATCH, "discretized": True, "restricted": True, "width": 640,
          "height": 480, "vfov": math.radians(60), "seed": 10}
CONTINUOUS = {"batch_size": BATCH, "discretized": False, "restricted": False, "width": 320,
              "height": 240, "vfov": 0.8, "seed": 3}


def make_sim(path, batch=BATCH, config=CONFIG):
    import MatterSim
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(path)
    sim.setRenderingEnabled(False)
    sim.setDiscretizedViewingAngles(config["discretized"])
    sim.setRestrictedNavigation(config["restricted"])
    sim.setCameraResolution(config["width"], config["height"])
    sim.setCameraVFOV(config["vfov"])
    sim.setBatchSize(batch)
    sim.setSeed(config["seed"])
    return sim


def snapshot(states):
    """One line of graph_sim_replay's output, from Python states."""
    out = []
    for s in states:
        out.append([s.scanId, s.step, s.location.viewpointId, s.heading, s.elevation, s.viewIndex,
                    [[v.viewpointId, v.rel_heading, v.rel_elevation, v.rel_distance]
                     for v in s.navigableLocations]])
    return out


def teacher_action(state, target, graph, rng, explore):
    """(index, heading delta, elevation delta) of R2R's teacher toward `target` (MS env.py
    _shortest_path_action), with a random move or turn at probability `explore`."""
    locs = state.navigableLocations
    if rng.random() < explore:
        r = rng.random()
        if r < 0.5 and len(locs) > 1:
            return rng.randrange(1, len(locs)), 0.0, 0.0
        return 0, rng.choice([-1.0, 1.0]) if r < 0.9 else 0.0, rng.choice([-1.0, 0.0, 1.0])
    here = state.location.viewpointId
    if here == target:
        return None
    path = graph.shortest_path(here, target)
    if len(path) < 2:
        return None
    nxt = path[1]
    for i, loc in enumerate(locs):
        if loc.viewpointId == nxt:
            # Turn until the target is within 30 degrees, and fix the elevation, then move.
            if loc.rel_heading > math.pi / 6.0:
                return 0, 1.0, 0.0
            if loc.rel_heading < -math.pi / 6.0:
                return 0, -1.0, 0.0
            if loc.rel_elevation > math.pi / 6.0 and state.viewIndex // 12 < 2:
                return 0, 0.0, 1.0
            if loc.rel_elevation < -math.pi / 6.0 and state.viewIndex // 12 > 0:
                return 0, 0.0, -1.0
            return i, 0.0, 0.0
    # Not in view: neutralise the elevation and turn toward the target.
    if state.viewIndex // 12 == 0:
        return 0, 0.0, 1.0
    if state.viewIndex // 12 == 2:
        return 0, 0.0, -1.0
    x, y, _ = graph.position(nxt)
    hx, hy, _ = graph.position(here)
    h = math.atan2(x - hx, y - hy)
    d = (h - state.heading + math.pi) % (2 * math.pi) - math.pi
    return 0, (1.0 if d > 0 else -1.0), 0.0


def drive(sim, graphs, starts, goals, steps, rng, explore=0.2, trace=None, snapshots=None):
    """Runs one batch episode: newEpisode at `starts` [(scan, vp, heading)], then up to `steps`
    makeAction calls of the teacher toward `goals`. Returns the viewpoint path of each agent."""
    scans = [s for s, _, _ in starts]
    vps = [v for _, v, _ in starts]
    headings = [h for _, _, h in starts]
    sim.newEpisode(scans, vps, headings, [0.0] * BATCH)
    ep = {"scans": scans, "viewpoints": vps, "headings": headings, "elevations": [0.0] * BATCH,
          "actions": []}
    if snapshots is not None:
        snapshots.append(snapshot(sim.getState()))
    paths = [[v] for v in vps]
    ended = [False] * BATCH
    for _ in range(steps):
        states = sim.getState()
        idx, dh, de = [], [], []
        for a, s in enumerate(states):
            act = None if ended[a] else teacher_action(s, goals[a], graphs[a], rng, explore)
            if act is None:
                ended[a] = True
                act = (0, 0.0, 0.0)
            idx.append(act[0])
            dh.append(act[1])
            de.append(act[2])
        if all(ended):
            break
        sim.makeAction(idx, dh, de)
        ep["actions"].append([idx, dh, de])
        for a, s in enumerate(sim.getState()):
            if s.location.viewpointId != paths[a][-1]:
                paths[a].append(s.location.viewpointId)
        if snapshots is not None:
            snapshots.append(snapshot(sim.getState()))
    if trace is not None:
        trace["episodes"].append(ep)
    return paths


def replay(path, trace):
    """The C++ GraphSim's states for `trace` (tests/python/graph_sim_replay.cpp)."""
    exe = os.path.join(BINARY, "bin", "graph_sim_replay")
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(trace, f)
        name = f.name
    try:
        out = subprocess.run([exe, path, name], check=True, capture_output=True, text=True).stdout
    finally:
        os.unlink(name)
    return [json.loads(line) for line in out.splitlines()]


def compare(python_states, cpp_states):
    assert len(python_states) == len(cpp_states), (len(python_states), len(cpp_states))
    for k, (p, c) in enumerate(zip(python_states, cpp_states)):
        if p != c:
            for a, (pa, ca) in enumerate(zip(p, c)):
                if pa != ca:
                    sys.exit("snapshot %d, agent %d differs:\n python %s\n c++    %s" % (k, a, pa, ca))
    return len(python_states)

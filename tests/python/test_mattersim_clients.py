"""MatterSim driven the way the common R2R codebases drive it (written for these tests, in the
shape of their environment code): a v0.1 EnvDrop/RecBERT-style environment (init(), scalar calls,
a 36-view sweep on a second simulator to find candidates, then +-30 degree turns until the chosen
candidate is in view, asserting it is the entry the sweep found, then the move), state for state
equal to the C++ GraphSim, and the same environment on a body in physics; and the list and value
semantics agents rely on: navigableLocations frozen at observation time, the location its first
entry, rel_heading a float32 value.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_clients.py
"""
import copy
import math
import os
import random
import struct
import sys

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import MatterSim  # noqa: E402
import navbridge  # noqa: E402

# EnvDrop's action table: (index, heading, elevation).
ACTIONS = {"left": (0, -1, 0), "right": (0, 1, 0), "up": (0, 0, 1), "down": (0, 0, -1)}
V01 = {"batch_size": 1, "discretized": True, "restricted": True, "width": 640, "height": 480,
       "vfov": math.radians(60), "seed": 10}


def v01_simulator(path, robot=None):
    """EnvDrop's simulator setup; with `robot`, on that body in physics (navbridge's one extra
    call)."""
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(path)
    sim.setRenderingEnabled(False)
    sim.setDiscretizedViewingAngles(True)
    sim.setCameraResolution(640, 480)
    sim.setCameraVFOV(math.radians(60))
    sim.setSeed(10)
    if robot:
        sim.setEmbodiment("physics", os.path.join(L.SOURCE, "configs", "robots", robot + ".yaml"))
    sim.init()
    return sim


def sweep_candidates(sweep, scan, vp):
    """The 36-view sweep: every neighbour, with the view it is nearest the centre of and its index
    there."""
    best = {}
    for ix in range(36):
        if ix == 0:
            sweep.newEpisode(scan, vp, 0, math.radians(-30))
        elif ix % 12 == 0:
            sweep.makeAction(0, 1.0, 1.0)
        else:
            sweep.makeAction(0, 1.0, 0)
        state = sweep.getState()
        assert state.viewIndex == ix, (state.viewIndex, ix)
        for j, loc in enumerate(state.navigableLocations[1:]):
            distance = math.sqrt(loc.rel_heading ** 2 + loc.rel_elevation ** 2)
            if loc.viewpointId not in best or distance < best[loc.viewpointId]["distance"]:
                best[loc.viewpointId] = {"distance": distance, "pointId": ix, "idx": j + 1}
    return best


class EnvDropStyleEnv:
    """One agent on a v0.1 simulator; moves to a neighbour by turning until it is in view."""

    def __init__(self, path, robot=None):
        self.sim = v01_simulator(path, robot)
        self.sweep = v01_simulator(path)  # the candidates' views are precomputed on the graph
        self.trace = {"config": V01, "episodes": []}
        self.states = []

    def reset(self, scan, vp, heading):
        self.sim.newEpisode(scan, vp, heading, 0)
        self.trace["episodes"].append({"scans": [scan], "viewpoints": [vp], "headings": [heading],
                                       "elevations": [0.0], "actions": []})
        self.states.append(L.snapshot([self.sim.getState()]))

    def take(self, index, heading, elevation):
        self.sim.makeAction(index, heading, elevation)
        self.trace["episodes"][-1]["actions"].append([[index], [float(heading)], [float(elevation)]])
        self.states.append(L.snapshot([self.sim.getState()]))

    def move_to(self, target):
        state = self.sim.getState()
        cand = sweep_candidates(self.sweep, state.scanId, state.location.viewpointId)[target]
        level, goal_level = state.viewIndex // 12, cand["pointId"] // 12
        while level < goal_level:
            self.take(*ACTIONS["up"])
            level += 1
        while level > goal_level:
            self.take(*ACTIONS["down"])
            level -= 1
        while self.sim.getState().viewIndex != cand["pointId"]:
            self.take(*ACTIONS["right"])
        state = self.sim.getState()
        assert state.navigableLocations[cand["idx"]].viewpointId == target, \
            "the sweep's index %d is not %s in view %d" % (cand["idx"], target, cand["pointId"])
        self.take(cand["idx"], 0, 0)


def start_episode(env, worlds, rng):
    """Resets `env` at a random node of a random scan; returns (graph, start, goal)."""
    g = worlds.graph(rng.choice(worlds.scans()))
    vps = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)]
    start, goal = rng.choice(vps), rng.choice(vps)
    env.reset(g.scan, start, rng.uniform(0, 2 * math.pi))
    return g, start, goal


def envdrop_episodes(path, worlds, rng, count):
    env = EnvDropStyleEnv(path)
    moves = 0
    for _ in range(count):
        g, start, goal = start_episode(env, worlds, rng)
        for nxt in g.shortest_path(start, goal)[1:]:
            env.move_to(nxt)
            assert env.sim.getState().location.viewpointId == nxt
            moves += 1
    assert moves > count, moves
    return L.compare(env.states, L.replay(path, env.trace))


def envdrop_physics(path, worlds, rng, count, robot):
    """The same environment on a body in physics: the sweep's candidate index still names the
    candidate (the embodied order is the node's), and the episodes reach their goals."""
    env = EnvDropStyleEnv(path, robot)
    reached = 0
    for _ in range(count):
        g, start, goal = start_episode(env, worlds, rng)
        for _ in range(3 * len(g.shortest_path(start, goal))):
            here = env.sim.getState().location.viewpointId
            if here == goal:
                reached += 1
                break
            env.move_to(g.shortest_path(here, goal)[1])
    assert reached >= 0.9 * count, (reached, count)
    return reached


def check_v01_api(path, scan, vp):
    sim = v01_simulator(path)
    sim.newEpisode(scan, vp, 0.5, 0)
    state = sim.getState()
    assert isinstance(state, MatterSim.SimState), type(state)
    assert state.location.point == [state.location.x, state.location.y, state.location.z]
    assert isinstance(state.navigableLocations, list)
    # A v0.1 state is a copy: it does not change with the simulator.
    step, loc = state.step, state.location.viewpointId
    sim.makeAction(1 if len(state.navigableLocations) > 1 else 0, 0, 0)
    assert (state.step, state.location.viewpointId) == (step, loc)
    assert sim.getState().step == step + 1
    # An empty viewpoint is a random start, drawn as v0.1 draws it; the heading is kept.
    sim.newEpisode(scan, "", 1.0, 0)
    assert sim.getState().location.viewpointId, "no random start"
    assert abs(sim.getState().heading - 2 * math.pi / 12 * 2) < 1e-12  # snapped: 1 rad -> 60 deg
    # Scalars on a batch are refused; init() on a batch too.
    batch = L.make_sim(path)
    batch.initialize()
    for call in (lambda: batch.newEpisode(scan, vp, 0.0, 0.0),
                 lambda: batch.makeAction(0, 0.0, 0.0)):
        try:
            call()
            sys.exit("a scalar call on a batch of 8 did not raise")
        except ValueError as e:
            assert "v0.1 API" in str(e), str(e)
    try:
        L.make_sim(path).init()
        sys.exit("init() on a batch of 8 did not raise")
    except ValueError as e:
        assert "setBatchSize(8)" in str(e), str(e)


def check_v02_lists(path, scan, vp, camera_height):
    sim = L.make_sim(path, batch=1)
    sim.initialize()
    sim.newEpisode([scan], [vp], [0.0], [0.0])
    # Turn until there is a neighbour to move to.
    for _ in range(12):
        if len(sim.getState()[0].navigableLocations) > 1:
            break
        sim.makeAction([0], [1.0], [0.0])
    state = sim.getState()[0]
    nav = state.navigableLocations
    assert len(nav) > 1, "no neighbour in view after a full turn"
    assert isinstance(nav, list)
    assert state.location == nav[0] and state.location is nav[0]
    # The pose is the location's floor point (camera_height below its camera) and the heading.
    x, y, z, h = state.pose
    loc = state.location
    assert (x, y, h) == (loc.x, loc.y, state.heading), state.pose
    if camera_height is not None:
        assert abs(loc.z - z - camera_height) < 1e-6, state.pose
    kept = copy.copy(nav)
    ids = [v.viewpointId for v in nav]
    target = nav[1]
    rel = (target.rel_heading, target.rel_elevation, target.rel_distance)
    assert rel != (0.0, 0.0, 0.0)
    assert nav.index(target) == 1 and (nav + [])[1] is target
    sim.makeAction([1], [0.0], [0.0])
    # The kept list is frozen; the state is live; the entry moved to became the location, its
    # rel_* zeroed as MatterSim's shared ViewPoint is.
    assert [v.viewpointId for v in nav] == ids and [v.viewpointId for v in kept] == ids
    assert state.location is target and state.location.viewpointId == ids[1]
    assert (target.rel_heading, target.rel_elevation, target.rel_distance) == (0.0, 0.0, 0.0)
    assert state.navigableLocations[0] is state.location
    assert state.navigableLocations is not state.navigableLocations  # a new list each access
    assert all(a is b for a, b in zip(state.navigableLocations, state.navigableLocations))
    # Staying keeps the location object.
    here = state.location
    sim.makeAction([0], [1.0], [0.0])
    assert state.location is here


def check_float32_headings(path, worlds, rng):
    """rel_heading is MatterSim's float32 atan2: every value is a float32; rel_elevation and
    rel_distance are doubles."""
    sim = L.make_sim(path, batch=1, config=L.CONTINUOUS)
    sim.initialize()
    checked = 0
    for scan in worlds.scans():
        g = worlds.graph(scan)
        for vp in [v for v in g.viewpoints() if g.included(v)][:40]:
            sim.newEpisode([scan], [vp], [rng.uniform(0, 2 * math.pi)], [0.0])
            for loc in sim.getState()[0].navigableLocations[1:]:
                h = loc.rel_heading
                assert struct.unpack("f", struct.pack("f", h))[0] == h, (scan, vp, h)
                checked += 1
    assert checked > 100, checked
    return checked


def main(which):
    if which == "mp3d":
        if not os.path.exists(os.path.join(L.MP3D, "scans.txt")):
            print("SKIP: ../shared/data/mp3d-connectivity is absent")
            return L.SKIP
        path, episodes = L.MP3D, 30
    else:
        path, episodes = L.WORLDS, 40
    worlds = navbridge.Worlds(path)
    rng = random.Random(7)
    states = envdrop_episodes(path, worlds, rng, episodes)
    reached = envdrop_physics(path, worlds, rng, 20, "vlnce") if which != "mp3d" else 0
    headings = check_float32_headings(path, worlds, rng)
    g = worlds.graph(worlds.scans()[0])
    vp = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)][0]
    check_v01_api(path, g.scan, vp)
    # The bundled worlds' cameras are 1.5 m above the floor; MP3D's heights vary per node.
    check_v02_lists(path, g.scan, vp, None if which == "mp3d" else 1.5)
    physics = ("; physics (vlnce): %d of 20 episodes reached their goal" % reached
               if which != "mp3d" else "; no meshes: physics not run")
    print("OK: %d v0.1 states identical to C++ GraphSim, %d float32 rel_headings, on %s%s"
          % (states, headings, path, physics))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "worlds"))

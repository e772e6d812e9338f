"""MatterSim driven the way the common R2R codebases drive it (written for these tests, in the
shape of their environment code), each environment unmodified in teleport and on a body in
physics (the simulator set-up's one setEmbodiment call is the only difference):

(a) a v0.1 EnvDrop/RecBERT-style environment (init(), scalar calls, a 36-view sweep on a second
    simulator to find candidates, then +-30 degree turns until the chosen candidate is in view,
    asserting it is the entry the sweep found, then the move);
(b) a v0.2 HAMT/DUET-style environment: one batch-1 simulator per agent, 36-view features read
    with h5py from `navbridge features --format hdf5` keyed '%s_%s' % (scan, viewpoint),
    candidates from a 36-view sweep, and every move a newEpisode on the chosen node (one or two
    edges away) facing the candidate's view, no makeAction at all;
(c) MatterSim's own R2R env.py shape: one batched simulator, features per viewIndex read from
    `navbridge features --format tsv`, the shortest-path teacher's (index, heading, elevation)
    actions through makeAction;

in teleport state for state equal to the C++ GraphSim (tests/python/graph_sim_replay.cpp), in
physics reaching their goals; and the list and value semantics agents rely on:
navigableLocations frozen at observation time, the location its first entry, rel_heading a
float32 value.

    PYTHONPATH=build/python NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_mattersim_clients.py

(b) needs h5py (python3-h5py, scripts/lib.sh); an interpreter without it re-runs the test with
/usr/bin/python3 when that one has it.
"""
import base64
import copy
import csv
import math
import os
import random
import struct
import subprocess
import sys
import tempfile

try:
    import h5py
except ImportError:
    h5py = None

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


def export_features(tmp, fmt):
    """`navbridge features` of every bundled world, small views (the values are not the point
    here: the keys and rows agents index are)."""
    config = os.path.join(tmp, "render.yaml")
    with open(config, "w") as f:
        f.write("width: 16\nheight: 16\nvfov_deg: 60\n")
    out = os.path.join(tmp, "features." + fmt)
    cmd = [os.path.join(L.BINARY, "bin", "navbridge"), "features", "--render-config", config,
           "--format", fmt, "--quiet", "--out", out]
    for name in sorted(os.listdir(L.WORLDS)):
        if os.path.exists(os.path.join(L.WORLDS, name, "world.yaml")):
            cmd += ["--world", os.path.join(L.WORLDS, name)]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert r.returncode == 0, (cmd, r.stdout)
    return out


class DuetStyleEnv:
    """HAMT/DUET's environment: a simulator per agent (batch 1 each), HDF5 features, candidates
    from a sweep of the 36 views, moves by newEpisode."""

    def __init__(self, path, feature_file, batch, robot=None):
        self.features = h5py.File(feature_file, "r")
        self.sims = []
        for _ in range(batch):
            sim = MatterSim.Simulator()
            sim.setNavGraphPath(path)
            sim.setRenderingEnabled(False)
            sim.setDiscretizedViewingAngles(True)
            sim.setCameraResolution(640, 480)
            sim.setCameraVFOV(math.radians(60))
            sim.setBatchSize(1)
            if robot:
                sim.setEmbodiment("physics",
                                  os.path.join(L.SOURCE, "configs", "robots", robot + ".yaml"))
            sim.initialize()
            self.sims.append(sim)
        self.sweeper = MatterSim.Simulator()  # candidates are swept on the graph
        self.sweeper.setNavGraphPath(path)
        self.sweeper.setRenderingEnabled(False)
        self.sweeper.setDiscretizedViewingAngles(True)
        self.sweeper.setCameraResolution(640, 480)
        self.sweeper.setCameraVFOV(math.radians(60))
        self.sweeper.setBatchSize(1)
        self.sweeper.initialize()
        self.candidates = {}
        self.traces = [{"config": V01, "episodes": []} for _ in range(batch)]
        self.states = [[] for _ in range(batch)]

    def feature(self, scan, viewpoint):
        ft = self.features["%s_%s" % (scan, viewpoint)][...]
        assert ft.shape[0] == 36, ft.shape
        return ft

    def _record(self, i, scan, vp, heading, elevation):
        self.traces[i]["episodes"].append({"scans": [scan], "viewpoints": [vp],
                                           "headings": [heading], "elevations": [elevation],
                                           "actions": []})
        self.states[i].append(L.snapshot(self.sims[i].getState()))

    def new_episodes(self, scans, viewpoints, headings):
        for i, (scan, vp, heading) in enumerate(zip(scans, viewpoints, headings)):
            self.sims[i].newEpisode([scan], [vp], [heading], [0.0])
            self._record(i, scan, vp, heading, 0.0)

    def candidates_of(self, scan, viewpoint):
        """{neighbour: view index it is nearest the centre of}, swept once per node."""
        key = "%s_%s" % (scan, viewpoint)
        if key not in self.candidates:
            best = {}
            for ix in range(36):
                if ix == 0:
                    self.sweeper.newEpisode([scan], [viewpoint], [0.0], [math.radians(-30)])
                elif ix % 12 == 0:
                    self.sweeper.makeAction([0], [1.0], [1.0])
                else:
                    self.sweeper.makeAction([0], [1.0], [0.0])
                state = self.sweeper.getState()[0]
                for loc in state.navigableLocations[1:]:
                    d = math.hypot(loc.rel_heading, loc.rel_elevation)
                    if loc.viewpointId not in best or d < best[loc.viewpointId][0]:
                        best[loc.viewpointId] = (d, ix)
            self.candidates[key] = {vp: ix for vp, (_, ix) in best.items()}
        return self.candidates[key]

    def observe(self):
        obs = []
        for sim in self.sims:
            state = sim.getState()[0]
            vp = state.location.viewpointId
            ft = self.feature(state.scanId, vp)
            cands = self.candidates_of(state.scanId, vp)
            obs.append({"scan": state.scanId, "viewpoint": vp, "viewIndex": state.viewIndex,
                        "feature": ft, "candidates": {c: ft[ix] for c, ix in cands.items()},
                        "state": state})
        return obs

    def make_equiv_action(self, i, scan, path):
        """Moves agent i along `path` (a neighbour, or further through it) with one newEpisode,
        facing the view its last edge was swept in, as DUET's make_equiv_action does."""
        ix = self.candidates_of(scan, path[-2])[path[-1]]
        heading, elevation = (ix % 12) * math.radians(30), (ix // 12 - 1) * math.radians(30)
        self.sims[i].newEpisode([scan], [path[-1]], [heading], [elevation])
        self._record(i, scan, path[-1], heading, elevation)


def duet_episodes(path, worlds, rng, count, robot=None):
    """(b): batches of 4 on one scan each, the teacher choosing the next node of the shortest
    path (sometimes the one after it, as DUET's global actions jump); returns (states compared
    with C++ or None, agents that reached their goal, agents)."""
    env = DuetStyleEnv(path, FEATURES["hdf5"], 4, robot)
    reached, agents, moves = 0, 0, 0
    for _ in range(count):
        g = worlds.graph(rng.choice(worlds.scans()))
        vps = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)]
        pairs = []
        while len(pairs) < 4:
            a, b = rng.choice(vps), rng.choice(vps)
            if 3 <= len(g.shortest_path(a, b)) <= 7:
                pairs.append((a, b))
        env.new_episodes([g.scan] * 4, [a for a, _ in pairs],
                         [rng.uniform(0, 2 * math.pi) for _ in pairs])
        goals = [b for _, b in pairs]
        for _ in range(12):
            obs = env.observe()
            todo = [i for i, o in enumerate(obs) if o["viewpoint"] != goals[i]]
            if not todo:
                break
            for i in todo:
                route = g.shortest_path(obs[i]["viewpoint"], goals[i])
                assert route[1] in obs[i]["candidates"], (route[1], obs[i]["candidates"])
                jump = 3 if len(route) > 2 and rng.random() < 0.3 else 2
                env.make_equiv_action(i, g.scan, route[:jump])
                moves += 1
            if robot:  # the newEpisode moves were driven, each with its outcome
                for i in todo:
                    assert env.sims[i].getState()[0].actionOutcome, i
        for i, o in enumerate(env.observe()):
            agents += 1
            reached += o["viewpoint"] == goals[i]
    env.features.close()
    assert moves > count, moves
    if robot:
        return None, reached, agents
    compared = sum(L.compare(env.states[i], L.replay(path, env.traces[i]))
                   for i in range(len(env.sims)))
    assert reached == agents, (reached, agents)
    return compared, reached, agents


def read_tsv_features(name):
    """EnvDrop / MatterSim env.py's reader of the ResNet TSV: {scan_viewpoint: 36 rows}."""
    csv.field_size_limit(sys.maxsize)
    out = {}
    with open(name, newline="") as f:
        for item in csv.DictReader(f, delimiter="\t", fieldnames=["scanId", "viewpointId",
                                                                   "image_w", "image_h", "vfov",
                                                                   "features"]):
            data = base64.b64decode(item["features"])
            floats = struct.unpack("<%df" % (len(data) // 4), data)
            d = len(floats) // 36
            out[item["scanId"] + "_" + item["viewpointId"]] = [floats[k * d:(k + 1) * d]
                                                               for k in range(36)]
    return out


class R2RStyleBatch:
    """MatterSim's tasks/R2R/env.py: EnvBatch over one batched simulator, features per
    viewIndex, the shortest-path teacher's actions as (index, heading, elevation)."""

    def __init__(self, path, features, robot=None):
        self.features = features
        self.sim = L.make_sim(path)
        if robot:
            self.sim.setEmbodiment("physics",
                                   os.path.join(L.SOURCE, "configs", "robots", robot + ".yaml"))
        self.sim.initialize()
        self.trace = {"config": L.CONFIG, "episodes": []}
        self.states = []

    def new_episodes(self, scans, viewpoints, headings):
        self.sim.newEpisode(scans, viewpoints, headings, [0.0] * len(scans))
        self.trace["episodes"].append({"scans": scans, "viewpoints": viewpoints,
                                       "headings": headings, "elevations": [0.0] * len(scans),
                                       "actions": []})
        self.states.append(L.snapshot(self.sim.getState()))

    def get_states(self):
        """[(feature of the current view, state)]."""
        out = []
        for state in self.sim.getState():
            key = state.scanId + "_" + state.location.viewpointId
            out.append((self.features[key][state.viewIndex], state))
        return out

    def make_actions(self, actions):
        idx, dh, de = [], [], []
        for index, heading, elevation in actions:
            idx.append(index)
            dh.append(float(heading))
            de.append(float(elevation))
        self.sim.makeAction(idx, dh, de)
        self.trace["episodes"][-1]["actions"].append([idx, dh, de])
        self.states.append(L.snapshot(self.sim.getState()))


def r2r_episodes(path, worlds, rng, count, robot=None):
    """(c): batches of 8 on random scans, the teacher (no exploration) until every agent is at
    its goal."""
    env = R2RStyleBatch(path, FEATURES["tsv"], robot)
    reached, agents = 0, 0
    for _ in range(count):
        starts, goals, graphs = [], [], []
        while len(starts) < L.BATCH:
            g = worlds.graph(rng.choice(worlds.scans()))
            vps = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)]
            a, b = rng.choice(vps), rng.choice(vps)
            if 3 <= len(g.shortest_path(a, b)) <= 7:
                starts.append((g.scan, a, rng.uniform(0, 2 * math.pi)))
                goals.append(b)
                graphs.append(g)
        env.new_episodes([s for s, _, _ in starts], [v for _, v, _ in starts],
                         [h for _, _, h in starts])
        for _ in range(60):
            obs = env.get_states()
            for feature, _ in obs:
                assert len(feature) == 128, len(feature)
            actions = []
            for a, (_, state) in enumerate(obs):
                act = L.teacher_action(state, goals[a], graphs[a], rng, 0.0)
                actions.append(act if act is not None else (0, 0, 0))
            if all(act == (0, 0, 0) for act in actions):
                break
            env.make_actions(actions)
        for a, (_, state) in enumerate(env.get_states()):
            agents += 1
            reached += state.location.viewpointId == goals[a]
    if robot:
        return None, reached, agents
    assert reached == agents, (reached, agents)
    return L.compare(env.states, L.replay(path, env.trace)), reached, agents


FEATURES = {}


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
    clients = ""
    if which != "mp3d":
        with tempfile.TemporaryDirectory() as tmp:
            FEATURES["tsv"] = read_tsv_features(export_features(tmp, "tsv"))
            FEATURES["hdf5"] = export_features(tmp, "hdf5")
            r2r = r2r_episodes(path, worlds, rng, 6)
            r2r_body = r2r_episodes(path, worlds, rng, 4, "vlnce")
            assert r2r_body[1] >= 0.85 * r2r_body[2], r2r_body
            duet = duet_episodes(path, worlds, rng, 6)
            duet_body = duet_episodes(path, worlds, rng, 4, "vlnce")
            assert duet_body[1] >= 0.85 * duet_body[2], duet_body
        clients = ("; (c) R2R env.py: %d batch states = C++, physics %d of %d at the goal; "
                   "(b) DUET: %d states = C++, physics %d of %d at the goal"
                   % (r2r[0], r2r_body[1], r2r_body[2], duet[0], duet_body[1], duet_body[2]))
    headings = check_float32_headings(path, worlds, rng)
    g = worlds.graph(worlds.scans()[0])
    vp = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)][0]
    check_v01_api(path, g.scan, vp)
    # The bundled worlds' cameras are 1.5 m above the floor; MP3D's heights vary per node.
    check_v02_lists(path, g.scan, vp, None if which == "mp3d" else 1.5)
    physics = ("; physics (vlnce): %d of 20 episodes reached their goal" % reached
               if which != "mp3d" else "; no meshes: physics not run")
    print("OK: (a) %d v0.1 states identical to C++ GraphSim, %d float32 rel_headings, on %s%s%s"
          % (states, headings, path, physics, clients))
    return 0


if __name__ == "__main__":
    which = sys.argv[1] if len(sys.argv) > 1 else "worlds"
    if which != "mp3d" and h5py is None:
        # The HAMT/DUET client reads HDF5 as they do, with h5py; Debian's interpreter has it.
        system = "/usr/bin/python3"
        if os.path.realpath(sys.executable) != os.path.realpath(system) and os.path.exists(system) \
                and subprocess.run([system, "-c", "import h5py"]).returncode == 0:
            print("no h5py in %s: running under %s" % (sys.executable, system), flush=True)
            os.execv(system, [system] + sys.argv)
        print("SKIP: h5py is absent (python3-h5py, scripts/lib.sh)")
        sys.exit(L.SKIP)
    sys.exit(main(which))

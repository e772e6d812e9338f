"""The R2R agent loop of r2r_loop.py on a bundled world in physics mode (setEmbodiment): it
completes, every location is a graph node the body is localised on, the true pose and action
outcomes are reported, and the localised paths score with the official metrics.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_physics_e2e.py [kinematic|physics]
"""
import math
import os
import random
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import MatterSim  # noqa: E402
import navbridge  # noqa: E402


def check_meshes_per_scan(mode, robot):
    """A connectivity folder that lists a scan without a mesh (clients list MP3D's ZMojNkEp431
    for angle features) runs embodied on the scans that have one; an episode on the other is a
    clear error, raised before any agent's body changes."""
    with tempfile.TemporaryDirectory() as tmp:
        conn, scenes = os.path.join(tmp, "connectivity"), os.path.join(tmp, "scans")
        os.makedirs(conn)
        os.makedirs(os.path.join(scenes, "house0001"))
        shutil.copy(os.path.join(L.WORLDS, "house0001", "connectivity.json"),
                    os.path.join(conn, "house0001_connectivity.json"))
        shutil.copy(os.path.join(L.WORLDS, "house0002", "connectivity.json"),
                    os.path.join(conn, "ZMojNkEp431_connectivity.json"))
        with open(os.path.join(conn, "scans.txt"), "w") as f:
            f.write("house0001\nZMojNkEp431\n")
        shutil.copy(os.path.join(L.WORLDS, "house0001", "house.glb"),
                    os.path.join(scenes, "house0001", "house0001.glb"))
        sim = L.make_sim(conn, batch=2)
        sim.setDatasetPath(scenes)
        sim.setEmbodiment(mode, robot)
        worlds = navbridge.Worlds(conn)
        a = [v for v in worlds.graph("house0001").viewpoints()][0]
        b = [v for v in worlds.graph("ZMojNkEp431").viewpoints()][0]
        sim.newEpisode(["house0001"] * 2, [a, a], [0.0, 0.0], [0.0, 0.0])
        before = [s.pose for s in sim.getState()]
        try:
            sim.newEpisode(["house0001", "ZMojNkEp431"], [a, b], [1.0, 1.0], [0.0, 0.0])
            sys.exit("an episode on a scan without a mesh did not raise")
        except ValueError as e:
            assert "no mesh ZMojNkEp431/ZMojNkEp431.glb" in str(e), str(e)
            # ... naming every file looked for.
            for ext in (".glb", ".gltf", ".obj", ".ply"):
                looked = os.path.join(scenes, "ZMojNkEp431", "ZMojNkEp431" + ext)
                assert looked in str(e), (looked, str(e))
        assert [s.pose for s in sim.getState()] == before


def check_graph_beside_worlds(mode, robot):
    """A folder of worlds plus a Matterport3D graph kept beside them (ZMojNkEp431's, for angle
    features) initialises, in teleport and embodied; teleport runs on that graph; an embodied
    episode there, or an image of it, is a ValueError naming the scan, its graph file and where
    its world folder was looked for, raised before any body changes."""
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("house0001", "house0002"):
            os.symlink(os.path.join(L.WORLDS, name), os.path.join(tmp, name))
        shutil.copy(os.path.join(L.WORLDS, "house0003", "connectivity.json"),
                    os.path.join(tmp, "ZMojNkEp431_connectivity.json"))
        worlds = navbridge.Worlds(tmp)
        assert sorted(worlds.scans()) == ["ZMojNkEp431", "house0001", "house0002"], \
            worlds.scans()
        a = [v for v in worlds.graph("house0001").viewpoints()][0]
        b = [v for v in worlds.graph("ZMojNkEp431").viewpoints()][0]
        graph_file = os.path.join(tmp, "ZMojNkEp431_connectivity.json")
        teleport = L.make_sim(tmp, batch=1)
        teleport.setRenderingEnabled(True)
        teleport.initialize()
        teleport.newEpisode(["ZMojNkEp431"], [b], [0.0], [0.0])
        assert teleport.getState()[0].location.viewpointId == b
        try:
            teleport.getState()[0].rgb
            sys.exit("an image of a graph-only scan did not raise")
        except ValueError as e:
            assert "scan ZMojNkEp431 has no mesh" in str(e) and graph_file in str(e), str(e)
        sim = L.make_sim(tmp, batch=2)
        sim.setEmbodiment(mode, robot)
        sim.newEpisode(["house0001"] * 2, [a, a], [0.0, 0.0], [0.0, 0.0])
        before = [s.pose for s in sim.getState()]
        try:
            sim.newEpisode(["house0001", "ZMojNkEp431"], [a, b], [1.0, 1.0], [0.0, 0.0],
                           reset=True)
            sys.exit("an embodied episode on a graph-only scan did not raise")
        except ValueError as e:
            msg = str(e)
            assert "scan ZMojNkEp431 has no mesh" in msg and graph_file in msg, msg
            assert "world.yaml is named ZMojNkEp431" in msg, msg
        assert [s.pose for s in sim.getState()] == before


def main(mode):
    world = os.path.join(L.WORLDS, "house0001")
    robot = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
    episodes = navbridge.world_episodes(world, "val_seen_r2r")[: L.BATCH]
    worlds = navbridge.Worlds(world)
    graph = worlds.graph(episodes[0].scan)
    sim = L.make_sim(world)
    try:
        sim.setEmbodiment("physics")
        sys.exit("setEmbodiment without a robot did not raise")
    except ValueError as e:
        assert "robot" in str(e), str(e)
    sim.setEmbodiment(mode, robot)
    assert sim.embodiment() == mode
    starts = [(e.scan, e.path[0], e.heading) for e in episodes]
    goals = [e.path[-1] for e in episodes]
    rng = random.Random(5)
    paths = L.drive(sim, [graph] * L.BATCH, starts, goals, 60, rng, explore=0.0)
    outcomes = set()
    for s in sim.getState():
        assert s.embodiment == mode
        x, y, z, h = s.pose
        assert all(math.isfinite(v) for v in (x, y, z, h))
        assert graph.included(s.location.viewpointId)
        outcomes.add(s.actionOutcome)
    scores = [graph.score(e.path, p) for e, p in zip(episodes, paths)]
    sr = sum(sc["success"] for sc in scores) / len(scores)
    ndtw = sum(sc["ndtw"] for sc in scores) / len(scores)
    assert all(math.isfinite(sc["spl"]) for sc in scores)
    assert sr >= 0.5, (sr, paths)
    # After max_actions moves the body's episode ends; later moves only report it.
    short = L.make_sim(world, batch=1)
    short.setEmbodiment("kinematic", robot, max_actions=1)
    e = episodes[0]
    short.newEpisode([e.scan], [e.path[0]], [e.heading], [0.0])
    for _ in range(2):
        locs = short.getState()[0].navigableLocations
        short.makeAction([1 if len(locs) > 1 else 0], [1.0], [0.0])
    s = short.getState()[0]
    assert s.episodeEnded, s.actionOutcome
    # Noise profiles (docs/robustness.md): the same loop runs with LoCoBot noise; teleport
    # refuses one.
    noisy = L.make_sim(world)
    noisy.setEmbodiment(mode, robot, noise=os.path.join(L.SOURCE, "configs", "noise",
                                                        "locobot.yaml"))
    L.drive(noisy, [graph] * L.BATCH, starts, goals, 20, random.Random(5), explore=0.0)
    try:
        L.make_sim(world).setEmbodiment("teleport", "", noise=os.path.join(
            L.SOURCE, "configs", "noise", "locobot.yaml"))
        sys.exit("teleport with noise did not raise")
    except ValueError as e:
        assert "no body" in str(e), str(e)
    check_meshes_per_scan(mode, robot)
    check_graph_beside_worlds(mode, robot)
    print("OK: %s: %d episodes, SR %.3f, nDTW %.3f, last outcomes %s" %
          (mode, len(scores), sr, ndtw, sorted(outcomes)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "physics"))

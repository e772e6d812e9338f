"""MatterSim in teleport mode, driven like R2R agents drive it, gives the same states as the C++
GraphSim (replayed by tests/python/graph_sim_replay), on the bundled worlds and, when
../shared/data/mp3d-connectivity is present, on the 90 real Matterport3D graphs. Also: MatterSim's
exceptions and messages.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_teleport.py [worlds|mp3d]
"""
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import MatterSim  # noqa: E402
import navbridge  # noqa: E402


def starts_and_goals(worlds, rng, count):
    """`count` batches of 8 (start, goal) pairs on random scans, goals 3-7 hops away."""
    scans = worlds.scans()
    out = []
    for _ in range(count):
        starts, goals, graphs = [], [], []
        for _ in range(L.BATCH):
            while True:
                g = worlds.graph(rng.choice(scans))
                vps = [v for v in g.viewpoints() if g.included(v) and g.neighbours(v)]
                s = rng.choice(vps)
                t = rng.choice(vps)
                if 3 <= len(g.shortest_path(s, t)) <= 8:
                    break
            starts.append((g.scan, s, rng.uniform(0, 2 * math.pi)))
            goals.append(t)
            graphs.append(g)
        out.append((starts, goals, graphs))
    return out


def check_errors(path, scan, vp):
    sim = L.make_sim(path, batch=1)
    try:
        sim.makeAction([0], [0.0], [0.0])
        sys.exit("makeAction before initialize did not raise")
    except RuntimeError:
        pass
    for scans, vps, text in [([scan], ["0" * 32], "Could not find viewpointId"),
                             (["no_such_scan"], [vp], "unknown scan")]:
        try:
            sim.newEpisode(scans, vps, [0.0], [0.0])
            sys.exit("bad newEpisode did not raise")
        except ValueError as e:
            assert text in str(e), str(e)
    sim.newEpisode([scan], [vp], [0.0], [0.0])
    for args, text in [(([99], [0.0], [0.0]), "Invalid action index"),
                       (([0, 0], [0.0, 0.0], [0.0, 0.0]), "expected 1 entries"),
                       (([0], [float("nan")], [0.0]), "finite")]:
        try:
            sim.makeAction(*args)
            sys.exit("bad makeAction did not raise")
        except ValueError as e:
            assert text in str(e), str(e)
    try:
        sim.makeAction(["x"], [0.0], [0.0])
        sys.exit("makeAction with a string index did not raise")
    except TypeError:
        pass
    assert sim.setElevationLimits(-0.5, 0.5) is True
    assert sim.setElevationLimits(0.1, 0.5) is False
    # The HAMT 36-view sweep (spec §2.8): viewIndex follows the sweep.
    sweep = L.make_sim(path, batch=1)
    sweep.newEpisode([scan], [vp], [0.0], [math.radians(-30)])
    assert sweep.getState()[0].viewIndex == 0
    for ix in range(1, 36):
        sweep.makeAction([0], [1.0], [1.0] if ix % 12 == 0 else [0.0])
        assert sweep.getState()[0].viewIndex == ix, (ix, sweep.getState()[0].viewIndex)
    s = sim.getState()[0]
    assert s.rgb is None and s.depth is None
    assert len(s.navigableLocations) >= 1 and s.navigableLocations[0].viewpointId == vp
    assert [v.viewpointId for v in s.navigableLocations] == [v.viewpointId for v in s.navigableLocations[:]]


def main(which):
    if which == "mp3d":
        if not os.path.exists(os.path.join(L.MP3D, "scans.txt")):
            print("SKIP: ../shared/data/mp3d-connectivity is absent")
            return L.SKIP
        path, batches, steps = L.MP3D, 40, 40
    else:
        path, batches, steps = L.WORLDS, 12, 40
    worlds = navbridge.Worlds(path)
    total = 0
    for config in (L.CONFIG, L.CONTINUOUS):
        rng = random.Random(2024)
        sim = L.make_sim(path, config=config)
        trace = {"config": config, "episodes": []}
        states = []
        moves = 0
        for starts, goals, graphs in starts_and_goals(worlds, rng, batches):
            paths = L.drive(sim, graphs, starts, goals, steps, rng, trace=trace, snapshots=states)
            moves += sum(len(p) - 1 for p in paths)
        # newRandomEpisode draws as MatterSim does (seeded viewpoints, fixed headings).
        scans = [rng.choice(worlds.scans()) for _ in range(L.BATCH)]
        sim.newRandomEpisode(scans)
        states.append(L.snapshot(sim.getState()))
        trace["episodes"].append({"random_scans": scans, "actions": []})
        total += L.compare(states, L.replay(path, trace))
        assert moves > batches * L.BATCH, moves  # the agents did move
    g = worlds.graph(worlds.scans()[0])
    vp = [v for v in g.viewpoints() if g.included(v)][0]
    check_errors(path, g.scan, vp)
    excluded = [(s, v) for s in worlds.scans() for v in worlds.graph(s).viewpoints()
                if not worlds.graph(s).included(v)]
    if excluded:  # the real graphs have some
        sim = L.make_sim(path, batch=1)
        try:
            sim.newEpisode([excluded[0][0]], [excluded[0][1]], [0.0], [0.0])
            sys.exit("an excluded viewpoint did not raise")
        except ValueError as e:
            assert "is excluded from the connectivity graph" in str(e), str(e)
    print("OK: %d batch states identical to C++ GraphSim on %s" % (total, path))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "worlds"))

"""The R2R agent loop of r2r_loop.py on a bundled world in physics mode (setEmbodiment): it
completes, every location is a graph node the body is localised on, the true pose and action
outcomes are reported, and the localised paths score with the official metrics.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_physics_e2e.py [kinematic|physics]
"""
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import MatterSim  # noqa: E402
import navbridge  # noqa: E402


def main(mode):
    world = os.path.join(L.WORLDS, "house_0001")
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
    print("OK: %s: %d episodes, SR %.3f, nDTW %.3f, last outcomes %s" %
          (mode, len(scores), sr, ndtw, sorted(outcomes)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "physics"))

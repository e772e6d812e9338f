"""A body standing on a node sees teleport's candidates: on every node and every one of the 36
views of every bundled world, for bodies with cameras at 1.25 m (vlnce), 0.55 m (locobot) and
1.5 m (fetch), the embodied MatterSim's navigableLocations equal the teleport ones entry for entry
(ids, order, rel_heading, rel_elevation, rel_distance). The candidates are measured from the
body's position at the graph's camera height (docs/eval.md, "Candidates"); measured from the
body's own camera, a LoCoBot's neighbours sit 16 to 68 degrees up and their order changes.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_candidates.py
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

ROBOTS = ["vlnce", "locobot", "fetch"]


def sweep(sim, scan, vp):
    """The 36 views' navigableLocations at `vp` (the HAMT sweep: from view 0 to view 35)."""
    out = []
    sim.newEpisode([scan], [vp], [0.0], [math.radians(-30)])
    for ix in range(36):
        if ix:
            sim.makeAction([0], [1.0], [1.0] if ix % 12 == 0 else [0.0])
        s = sim.getState()[0]
        assert s.viewIndex == ix, (s.viewIndex, ix)
        out.append([(v.viewpointId, v.rel_heading, v.rel_elevation, v.rel_distance)
                    for v in s.navigableLocations])
    return out


def main():
    worlds = navbridge.Worlds(L.WORLDS)
    config = dict(L.CONFIG, batch_size=1)
    teleport = L.make_sim(L.WORLDS, batch=1, config=config)
    bodies = {}
    for robot in ROBOTS:
        bodies[robot] = L.make_sim(L.WORLDS, batch=1, config=config)
        # Each sweep places the body on its node afresh (newEpisode is no move here).
        bodies[robot].setEmbodiment("kinematic",
                                    os.path.join(L.SOURCE, "configs", "robots", robot + ".yaml"),
                                    new_episode_moves=False)
    states = 0
    for scan in worlds.scans():
        g = worlds.graph(scan)
        for vp in [v for v in g.viewpoints() if g.included(v)]:
            expected = sweep(teleport, scan, vp)
            for robot, sim in bodies.items():
                got = sweep(sim, scan, vp)
                for ix, (e, b) in enumerate(zip(expected, got)):
                    if e != b:
                        sys.exit("%s: %s %s view %d:\n teleport %s\n embodied %s"
                                 % (robot, scan, vp, ix, e, b))
                states += 36
    assert states > 3 * 36 * 100, states
    print("OK: %d node x view states of %d worlds, embodied (%s) = teleport"
          % (states, len(worlds.scans()), ", ".join(ROBOTS)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

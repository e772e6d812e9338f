"""An embodied newEpisode is a move (DUET/HAMT-style agents move by calling newEpisode on the next
node of a path): on the running episode's scan, to a node the graph reaches from where the body
is localised, the body is driven edge by edge along the graph's shortest path, each edge a step
with its outcome in actionOutcome, exactly as the same edges taken with makeAction (same true
poses); the camera then takes the new heading and elevation. reset=True, new_episode_moves=False,
another scan, or a body whose episode ended start afresh; teleport stays MatterSim's.

    PYTHONPATH=build/python python3 tests/python/test_mattersim_new_episode_e2e.py [physics|kinematic]
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

ROBOT = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
UNRESTRICTED = dict(L.CONFIG, batch_size=1, restricted=False)


def body_sim(mode, **kw):
    sim = L.make_sim(L.WORLDS, batch=1, config=UNRESTRICTED)
    sim.setEmbodiment(mode, ROBOT, **kw)
    sim.initialize()
    return sim


def far_pair(g, edges):
    """Two included nodes `edges` edges apart on the shortest path."""
    vps = sorted(v for v in g.viewpoints() if g.included(v) and g.neighbours(v))
    for a in vps:
        for b in vps:
            if len(g.shortest_path(a, b)) == edges + 1:
                return a, b
    raise AssertionError("no pair %d edges apart in %s" % (edges, g.scan))


def by_make_action(mode, scan, path, heading):
    """The same edges taken with makeAction (unrestricted: every neighbour is a candidate)."""
    sim = body_sim(mode)
    sim.newEpisode([scan], [path[0]], [heading], [0.0])
    poses = []
    for nxt in path[1:]:
        s = sim.getState()[0]
        ids = [v.viewpointId for v in s.navigableLocations]
        sim.makeAction([ids.index(nxt)], [0.0], [0.0])
        poses.append(sim.getState()[0].pose)
    return poses


def main(mode):
    worlds = navbridge.Worlds(os.path.join(L.WORLDS, "house0001"))
    g = worlds.graph("house0001")
    a, b = far_pair(g, 3)
    path = g.shortest_path(a, b)

    # A move: three edges, three steps, each reached; the poses those of makeAction's moves.
    sim = body_sim(mode)
    sim.newEpisode(["house0001"], [a], [0.5], [0.0])
    assert sim.getState()[0].step == 0
    poses = []
    for nxt in path[1:]:
        sim.newEpisode(["house0001"], [nxt], [1.0], [0.0])
        s = sim.getState()[0]
        assert s.location.viewpointId == nxt and s.actionOutcome == "reached", \
            (nxt, s.location.viewpointId, s.actionOutcome, s.actionReason)
        poses.append(s.pose)
    s = sim.getState()[0]
    assert s.step == 3, s.step
    assert abs(s.heading - 2 * math.pi / 12 * 2) < 1e-12  # snapped as newEpisode snaps: 60 deg
    expected = by_make_action(mode, "house0001", path, 0.5)
    assert poses == expected, (poses, expected)

    # Several edges in one call: driven along the shortest path, one step each.
    many = body_sim(mode)
    many.newEpisode(["house0001"], [a], [0.5], [0.0])
    many.newEpisode(["house0001"], [b], [1.0], [0.0])
    s = many.getState()[0]
    assert (s.location.viewpointId, s.step, s.actionOutcome) == (b, 3, "reached"), \
        (s.location.viewpointId, s.step, s.actionOutcome)
    assert s.pose == poses[-1], (s.pose, poses[-1])

    # A reset, asked for: the body stands on the node, step 0, its floor point exactly.
    x, y, z = g.position(a)
    for sim2, kw in ((body_sim(mode), {"reset": True}),
                     (body_sim(mode, new_episode_moves=False), {})):
        sim2.newEpisode(["house0001"], [b], [0.0], [0.0])
        sim2.newEpisode(["house0001"], [a], [0.0], [0.0], **kw)
        s = sim2.getState()[0]
        assert (s.location.viewpointId, s.step) == (a, 0), (s.location.viewpointId, s.step)
        assert abs(s.pose[0] - x) < 1e-6 and abs(s.pose[1] - y) < 1e-6, (s.pose, x, y)
    # v0.1's scalar newEpisode takes the keyword too.
    v01 = L.make_sim(L.WORLDS, batch=1, config=UNRESTRICTED)
    v01.setEmbodiment(mode, ROBOT)
    v01.init()
    v01.newEpisode("house0001", a, 0.0, 0.0)
    v01.newEpisode("house0001", b, 0.0, 0.0)
    assert v01.getState().step == 3
    v01.newEpisode("house0001", a, 0.0, 0.0, reset=True)
    assert v01.getState().step == 0

    # Another scan is a new episode.
    other = navbridge.Worlds(os.path.join(L.WORLDS, "house0002")).graph("house0002")
    c = sorted(v for v in other.viewpoints() if other.included(v))[0]
    multi = L.make_sim(L.WORLDS, batch=1, config=UNRESTRICTED)
    multi.setEmbodiment(mode, ROBOT)
    multi.initialize()
    multi.newEpisode(["house0001"], [a], [0.0], [0.0])
    multi.newEpisode(["house0002"], [c], [0.0], [0.0])
    s = multi.getState()[0]
    assert (s.scanId, s.location.viewpointId, s.step) == ("house0002", c, 0)

    # A move that ends the body's episode (max_actions) stops there; the next one is a reset.
    short = body_sim(mode, max_actions=2)
    short.newEpisode(["house0001"], [a], [0.0], [0.0])
    short.newEpisode(["house0001"], [b], [0.0], [0.0])
    s = short.getState()[0]
    assert s.episodeEnded and s.step == 2 and s.location.viewpointId == path[2], \
        (s.episodeEnded, s.step, s.location.viewpointId)
    short.newEpisode(["house0001"], [b], [0.0], [0.0])
    s = short.getState()[0]
    assert (s.location.viewpointId, s.step, s.episodeEnded) == (b, 0, False)

    # Teleport: MatterSim's newEpisode, whatever the keyword.
    tele = L.make_sim(L.WORLDS, batch=1, config=UNRESTRICTED)
    tele.initialize()
    tele.newEpisode(["house0001"], [a], [0.0], [0.0])
    tele.newEpisode(["house0001"], [b], [0.0], [0.0])
    assert (tele.getState()[0].step, tele.getState()[0].location.viewpointId) == (0, b)
    print("OK (%s): newEpisode moves along %d edges as makeAction does; resets when asked, on "
          "another scan and after the body's episode ended" % (mode, len(path) - 1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "physics"))

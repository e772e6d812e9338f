"""The navbridge module: worlds, robots, episodes, the bridge step by step, eval, results,
scoring and the DAgger expert, on a bundled world.

    PYTHONPATH=build/python python3 tests/python/test_navbridge.py
"""
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402


def main():
    world = os.path.join(L.WORLDS, "house_0001")
    robot = navbridge.load_robot(os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml"))
    assert robot["name"] == "vlnce" and robot["radius_m"] > 0
    episodes = navbridge.world_episodes(world, "val_seen_r2r")
    assert len(episodes) > 8
    worlds = navbridge.Worlds(world)
    assert worlds.mode == "teleport" and worlds.scans() == [episodes[0].scan]
    g = worlds.graph(episodes[0].scan)
    e = episodes[0]
    assert g.shortest_path(e.path[0], e.path[-1])[0] == e.path[0]
    try:
        g.neighbours("nope")
        sys.exit("unknown viewpoint did not raise")
    except ValueError as err:
        assert "Could not find viewpointId" in str(err)

    # The bridge step by step: the DAgger expert drives a session to the goal.
    session = navbridge.Session(worlds, e.scan)
    obs = session.reset(e, seed=3)
    expert = navbridge.DaggerExpert(g, e.path)
    assert expert.reference_is_shortest in (True, False)
    while not session.done:
        a = expert.next_action(obs["viewpoint"])
        if a["next"] is None:
            session.step("stop")
            break
        ids = [c["viewpoint"] for c in obs["candidates"]]
        assert a["case"] == "on-reference"
        session.step(ids.index(a["next"]))
        assert session.last_action["outcome"] == "reached"
        obs = session.observation
    rec = session.record()
    assert rec["end"] == "stop" and rec["discrete"]["success"] == 1.0, rec["end"]
    assert rec["discrete_path"] == e.path
    assert g.score(e.path, rec["discrete_path"])["ndtw"] == 1.0
    try:
        session.step(99)
        sys.exit("bad action did not raise")
    except ValueError:
        pass

    # Embodied, step by step: physics on the robot.
    phys = navbridge.Worlds(world, mode="physics",
                            robot=os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml"))
    s2 = navbridge.Session(phys, e.scan)
    obs = s2.reset(e, seed=3)
    first_pose = s2.pose
    ids = [c["viewpoint"] for c in obs["candidates"]]
    s2.step(ids.index(e.path[1]))
    assert s2.last_action["outcome"] in ("reached", "blocked", "stuck", "timeout", "no-plan")
    assert s2.pose != first_pose
    s2.step("stop")
    assert s2.done and s2.record()["mode"] == "physics"

    # Eval and results.
    out = tempfile.mkdtemp(prefix="navbridge_py_eval_")
    try:
        summary = navbridge.run_eval(worlds, episodes, agent="dagger", out=os.path.join(out, "run"))
        assert summary["discrete"]["success"] == 1.0, summary
        recs = navbridge.read_results(os.path.join(out, "run"))
        assert len(recs) == len(episodes) and recs[0]["agent"] == "dagger-expert"
    finally:
        shutil.rmtree(out)
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())

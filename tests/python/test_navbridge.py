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
    world = os.path.join(L.WORLDS, "house0001")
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
    for reference, path, field in (([], e.path, "reference"), (e.path, [], "path")):
        try:
            g.score(reference, path)
            sys.exit("score with an empty %s did not raise" % field)
        except ValueError as err:
            assert "score: %s: is empty" % field in str(err), str(err)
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
    assert obs["last"] is None
    first_pose = s2.pose
    ids = [c["viewpoint"] for c in obs["candidates"]]
    s2.step(ids.index(e.path[1]))
    assert s2.last_action["outcome"] in ("reached", "blocked", "stuck", "timeout", "no-plan")
    assert s2.pose != first_pose
    # The next observation says what became of the move, and where the body really is.
    if not s2.done:
        last = s2.observation["last"]
        assert last["outcome"] == s2.last_action["outcome"], last
        assert last["target"] == e.path[1], last
        assert len(last["pose"]) == 4
    s2.step("stop")
    assert s2.done and s2.record()["mode"] == "physics"

    # Eval and results.
    out = tempfile.mkdtemp(prefix="navbridge_py_eval_")
    try:
        summary = navbridge.run_eval(worlds, episodes, agent="dagger", out=os.path.join(out, "run"))
        assert summary["discrete"]["success"] == 1.0, summary
        recs = navbridge.read_results(os.path.join(out, "run"))
        assert len(recs) == len(episodes) and recs[0]["agent"] == "dagger-expert"

        # Every option of `navbridge eval` (bridge/run/eval_setup.h): noise, planner, threads,
        # shards and rendered views, with the command line's checks.
        noise = os.path.join(L.SOURCE, "configs", "noise", "locobot.yaml")
        kin = navbridge.Worlds(world, mode="kinematic",
                               robot=os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml"))
        noisy = navbridge.run_eval(kin, episodes, out=os.path.join(out, "noisy"), noise=noise,
                                   planner=os.path.join(L.SOURCE, "configs", "planner",
                                                        "rrtconnect.yaml"),
                                   threads=1, max_episodes=4)
        assert noisy["noise"]["profile"] == "locobot" and noisy["episodes"] == 4, noisy
        assert noisy["worlds"] == [os.path.abspath(world)], noisy
        assert all("noise" in a for r in navbridge.read_results(os.path.join(out, "noisy"))
                   for a in r["actions"])
        half = navbridge.run_eval(worlds, episodes, out=os.path.join(out, "half"), shard="0/2")
        assert 0 < half["episodes"] < len(episodes), half
        for bad, message in ((dict(noise=noise), "--noise"), (dict(shard="3"), "--shard"),
                             (dict(render_config=noise), "--render-config")):
            try:
                navbridge.run_eval(worlds, episodes, out=os.path.join(out, "bad"), **bad)
                sys.exit("run_eval accepted %r" % (bad,))
            except ValueError as e:
                assert message in str(e), (bad, str(e))
        seen = navbridge.run_eval(worlds, episodes[:1], out=os.path.join(out, "render"),
                                  render=True)
        assert seen["episodes"] == 1
    finally:
        shutil.rmtree(out)
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Session, Env and run_eval with action_space= (docs/python.md, "Agents off the graph"): moves
of each space execute as the records say, observations have the believed floor point and no
candidates, and wrong actions raise (Session, Env) or fail the episode (run_eval) naming what
is wrong; images= gives the egocentric view in rendered runs only.

    PYTHONPATH=build/python NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_session_spaces.py
"""
import math
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

ROBOT = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
WORLD = os.path.join(L.WORLDS, "house0001")


def raises(f, *words):
    try:
        f()
    except ValueError as e:
        for w in words:
            assert w in str(e), (w, str(e))
        return
    raise AssertionError("no ValueError: %s" % (words,))


def main():
    worlds = navbridge.Worlds(WORLD, mode="kinematic", robot=ROBOT)
    episodes = navbridge.world_episodes(WORLD, "val_seen_r2r")[:2]
    scan = episodes[0].scan

    s = navbridge.Session(worlds, scan, action_space="lowlevel")
    obs = s.reset(episodes[0])
    assert "candidates" not in obs and len(obs["position"]) == 3, obs
    heading = s.pose[3]
    assert s.step("turn_left")
    assert s.last_action["outcome"] == "reached", s.last_action
    assert s.last_action["move"] == "turn-left", s.last_action
    turned = (s.pose[3] - heading + math.pi) % (2 * math.pi) - math.pi
    assert abs(turned + math.radians(15)) < 1e-6, turned  # left is negative (clockwise positive)
    assert s.step({"action": "forward"})
    assert s.record()["actions"][-1]["move"] == "forward", s.record()["actions"][-1]
    raises(lambda: s.step("waypoint"), "step: action", "not an action of the lowlevel space")
    raises(lambda: s.step(2), "step: action", "expected an action of the lowlevel space")
    assert not s.step("stop") and s.done
    assert s.record()["action_space"] == "lowlevel"

    w = navbridge.Session(worlds, scan, action_space="waypoint")
    w.reset(episodes[0])
    raises(lambda: w.step({"action": "waypoint", "heading_rad": 0.0}), 'without "distance_m"')
    raises(lambda: w.step({"action": "waypoint", "heading_rad": float("nan"), "distance_m": 1}),
           '"heading_rad" is not finite')
    raises(lambda: w.step({"action": "waypoint", "heading_rad": True, "distance_m": 1}),
           '"heading_rad" is not a number')
    assert w.step({"action": "waypoint", "heading_rad": 0.25, "distance_m": 0.5})
    a = w.record()["actions"][-1]
    assert a["move"] == "waypoint" and a["move_heading_rad"] == 0.25, a
    assert a["move_distance_m"] == 0.5, a

    c = navbridge.Session(worlds, scan, action_space="command")
    c.reset(episodes[0])
    assert c.step({"action": "command", "turn_rad": -0.5, "distance_m": 0.0})
    assert c.record()["actions"][-1]["move"] == "command"
    raises(lambda: c.step("forward"), "not an action of the command space")

    raises(lambda: navbridge.Session(worlds, scan, action_space="flying"),
           "Session: action_space", "expected graph, lowlevel, waypoint or command")
    # The default is the graph, as before.
    g = navbridge.Session(worlds, scan)
    assert "candidates" in g.reset(episodes[0])

    # Images: the egocentric view at the true camera in every observation, as the protocol's
    # "images" with bytes; only with rendered observations.
    raises(lambda: navbridge.Session(worlds, scan, action_space="lowlevel", images=["rgb"]),
           "Session: images", 'need rendered observations: observations="rendered"')
    raises(lambda: navbridge.Session(worlds, scan, observations="rendered", images=["ir"]),
           "Session: images", 'expected a list of "rgb" and "depth", got ir')
    r = navbridge.Session(worlds, scan, action_space="lowlevel", observations="rendered",
                          images=["rgb", "depth"])
    first = r.reset(episodes[0])["images"]
    rgb, depth = first["rgb"], first["depth"]
    assert rgb["dtype"] == "uint8" and rgb["shape"] == (224, 224, 3), rgb["shape"]
    assert len(rgb["data"]) == 224 * 224 * 3 and len(set(rgb["data"])) > 10
    assert depth["dtype"] == "<f4" and depth["shape"] == (224, 224)
    assert len(depth["data"]) == 224 * 224 * 4
    r.step("turn_left")
    assert r.observation["images"]["rgb"]["data"] != rgb["data"]  # it turned
    assert "images" not in s.observation  # not asked for

    env = navbridge.Env(worlds, episodes, action_space="lowlevel")
    obs = env.reset()
    assert "action_space_n" not in obs and "position" in obs, obs
    obs, reward, done, info = env.step("forward")
    assert not done and info["action"]["move"] == "forward", info
    raises(lambda: env.step(0), "expected an action of the lowlevel space")
    obs, reward, done, info = env.step({"action": "stop"})
    assert done and info["record"]["action_space"] == "lowlevel"

    tmp = tempfile.mkdtemp(prefix="navbridge_spaces_")
    try:
        # A wrong answer fails its episode with the message; the run goes on.
        s = navbridge.run_eval(worlds, episodes, agent=lambda o: "turn_around", out=tmp + "/bad",
                               action_space="lowlevel", allow_errors=True, threads=1)
        assert s["outcomes"]["episode-error"] == 2, s["outcomes"]
        for r in navbridge.read_results(tmp + "/bad"):
            assert "returned 'turn_around' at step 0" in r["error"], r["error"]
            assert "not an action of the lowlevel space" in r["error"], r["error"]
        raises(lambda: navbridge.run_eval(worlds, episodes, agent="oracle", out=tmp + "/x",
                                          action_space="lowlevel"),
               "run_eval: action_space", "is for Python agents")
        raises(lambda: navbridge.run_eval(worlds, episodes, agent=lambda o: "stop", out=tmp + "/z",
                                          action_space="lowlevel", images=["rgb"]),
               "run_eval: images", "need rendered observations")
        shapes = []

        def look(obs):
            shapes.append(obs["images"]["rgb"]["shape"])
            return "turn_right" if obs["step"] < 1 else "stop"

        navbridge.run_eval(worlds, episodes[:1], agent=look, out=tmp + "/seen", threads=1,
                           action_space="lowlevel", observations="rendered", images=["rgb"])
        assert shapes == [(224, 224, 3)] * 2, shapes
        teleport = navbridge.Worlds(WORLD)
        raises(lambda: navbridge.run_eval(teleport, episodes, agent=lambda o: "stop",
                                          out=tmp + "/y", action_space="waypoint"),
               "robot", "required for agents of the waypoint action space")
    finally:
        shutil.rmtree(tmp)
    print("ok")


if __name__ == "__main__":
    main()

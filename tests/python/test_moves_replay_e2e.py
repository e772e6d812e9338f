"""Agents off the graph over the cmd: protocol (version 4) and in Python act exactly as built-in
agents do: the built-in oracle-lowlevel and oracle-waypoint run in physics mode with the vlnce
body on house0001 and house0002; docs/examples/replay_moves_agent.py (a cmd: agent) and a Python agent of run_eval
(action_space=) replay the moves recorded for each episode; the three runs give the same
records (trajectories, actions, metrics), and the oracles' continuous SR is at least 0.95.

    PYTHONPATH=build/python NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_moves_replay_e2e.py
"""
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

EXAMPLE = os.path.join(L.SOURCE, "docs", "examples", "replay_moves_agent.py")
sys.path.insert(0, os.path.dirname(EXAMPLE))
import replay_moves_agent  # noqa: E402

import navbridge  # noqa: E402

ROBOT = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
# (space, oracle, world): every episode of the world's val_seen_r2r set (36; about 2 s a run of
# them in physics on two cores).
CASES = [("lowlevel", "oracle-lowlevel", "house0001"), ("waypoint", "oracle-waypoint", "house0001"),
         ("lowlevel", "oracle-lowlevel", "house0002"), ("waypoint", "oracle-waypoint", "house0002")]


def comparable(records):
    """The records without what names the agent, keyed by instruction id."""
    out = {}
    for r in records:
        r = dict(r)
        r.pop("agent")
        r.pop("stop_reason", None)  # the oracles explain their stops; a replay cannot
        out[r["instr_id"]] = json.dumps(r, sort_keys=True)
    return out


class PyReplay:
    """The replay in Python: the same moves, as str for the lowlevel space, dicts otherwise. The
    workers' episodes interleave on it: its plans are keyed by episode."""

    def __init__(self, replies):
        self.replies = replies

    def act(self, obs):
        assert "candidates" not in obs and len(obs["position"]) == 3, obs
        plan = self.replies[obs["episode"]]
        k = obs["step"]
        if k >= len(plan):
            return "stop"
        reply = plan[k]
        return reply["action"] if len(reply) == 1 else reply


def main():
    tmp = tempfile.mkdtemp(prefix="navbridge_moves_replay_")
    try:
        for space, oracle, world_name in CASES:
            world = os.path.join(L.WORLDS, world_name)
            episodes = navbridge.world_episodes(world, "val_seen_r2r")
            count = len(episodes)
            worlds = navbridge.Worlds(world, mode="physics", robot=ROBOT)
            builtin = os.path.join(tmp, world_name + "_" + space + "_oracle")
            s = navbridge.run_eval(worlds, episodes, agent=oracle, out=builtin, threads=2)
            assert s["action_space"] == space, s["action_space"]
            sr = s["continuous"]["success"]
            assert sr >= 0.95, (oracle, sr)
            want = comparable(navbridge.read_results(builtin))
            assert len(want) == count, sorted(want)
            for rec in navbridge.read_results(builtin):
                assert rec["actions"] and all(a["move"] for a in rec["actions"]), rec["instr_id"]

            external = os.path.join(tmp, world_name + "_" + space + "_cmd")
            s_cmd = navbridge.run_eval(worlds, episodes, out=external, threads=2,
                                       agent="cmd:%s %s %s" % (sys.executable, EXAMPLE, builtin))
            got_space, replies = replay_moves_agent.moves(builtin)
            assert got_space == space, got_space
            python = os.path.join(tmp, world_name + "_" + space + "_python")
            s_py = navbridge.run_eval(worlds, episodes, agent=PyReplay(replies), out=python,
                                      threads=2, action_space=space)
            for name, run, summary in (("cmd", external, s_cmd), ("python", python, s_py)):
                assert summary["action_space"] == space, (name, summary["action_space"])
                assert summary["continuous"] == s["continuous"], (name, summary["continuous"])
                assert summary["discrete"] == s["discrete"], (name, summary["discrete"])
                got = comparable(navbridge.read_results(run))
                assert sorted(got) == sorted(want), (name, sorted(got), sorted(want))
                for k in want:
                    assert got[k] == want[k], (space, name, k, got[k], want[k])
            print("%s %s: %s SR %.3f over %d episodes; the cmd: and Python replays match" %
                  (world_name, space, oracle, sr, count))
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()

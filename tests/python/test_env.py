"""navbridge.Env, the Gym-style environment (docs/python.md, "Env"): rewards are the decrease in
graph distance to the goal plus the success reward on a STOP within 3 m, info carries the last
action, the pose and (when done) the record, which equals the Session's and eval's.

    PYTHONPATH=build/python python3 tests/python/test_env.py
"""
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

ROBOT = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")


def expect_value_error(f, text):
    try:
        f()
    except ValueError as err:
        assert text in str(err), (text, str(err))
        return
    sys.exit("no ValueError for " + text)


def follow(env, graph, e, stop_with):
    """Drives env along e's reference (as the oracle); returns the rewards, infos and last obs."""
    obs = env.reset()
    assert env.episode.instr_id == e.instr_id and obs["episode"] == e.instr_id
    assert obs["action_space_n"] == len(obs["candidates"]) + 1
    rewards, infos = [], []
    done = False
    while not done:
        ids = [c["viewpoint"] for c in obs["candidates"]]
        if obs["viewpoint"] == e.path[-1]:
            action = stop_with(obs)
        else:
            at = max(i for i, v in enumerate(e.path) if v == obs["viewpoint"])
            action = ids.index(e.path[at + 1])
        before = graph.distance(obs["viewpoint"], e.path[-1])
        obs, reward, done, info = env.step(action)
        # Once done, obs is the last observation before the end: the record has where it ended.
        here = info["record"]["discrete_path"][-1] if done else obs["viewpoint"]
        after = graph.distance(here, e.path[-1])
        assert abs(info["distance_to_goal_m"] - after) < 1e-12, info
        rewards.append((reward, before - after))
        infos.append(info)
    return rewards, infos, obs


def main():
    world = os.path.join(L.WORLDS, "house0001")
    episodes = navbridge.world_episodes(world, "val_seen_r2r")[:3]
    tmp = tempfile.mkdtemp(prefix="navbridge_py_env_")
    try:
        for mode in ("teleport", "physics"):
            worlds = navbridge.Worlds(world, mode=mode, robot="" if mode == "teleport" else ROBOT)
            graph = worlds.graph(episodes[0].scan)
            env = navbridge.Env(worlds, episodes, max_actions=30, success_reward=2.0)
            assert len(env) == len(episodes) and env.episode is None
            records = []
            for k, e in enumerate(episodes):
                # Stop by the string, and by the index action_space_n - 1.
                stop = (lambda o: "stop") if k % 2 == 0 else (lambda o: o["action_space_n"] - 1)
                rewards, infos, _ = follow(env, graph, e, stop)
                for reward, progress in rewards[:-1]:
                    assert abs(reward - progress) < 1e-12, (reward, progress)
                    assert progress > 0  # the reference moves towards the goal
                last_reward, last_progress = rewards[-1]
                assert abs(last_reward - (last_progress + 2.0)) < 1e-12, rewards[-1]
                assert all(i["action"]["outcome"] == "reached" for i in infos[:-1]), infos
                assert infos[-1]["action"] is None  # STOP executes no move
                assert all(i["record"] is None for i in infos[:-1])
                rec = infos[-1]["record"]
                assert rec["end"] == "stop" and rec["discrete"]["success"] == 1.0, rec["end"]
                assert rec["mode"] == mode and len(infos[-1]["pose"]) == 4
                records.append(rec)
            # The records are eval's (same seeds: the run seed and the instruction id).
            run = os.path.join(tmp, mode)
            navbridge.run_eval(worlds, episodes, out=run, threads=1)
            want = {r["instr_id"]: r for r in navbridge.read_results(run)}
            for rec in records:
                w = dict(want[rec["instr_id"]])
                got = dict(rec)
                for r in (w, got):
                    for key in ("agent", "split", "stop_reason"):
                        r.pop(key, None)
                assert got == w, (mode, rec["instr_id"])

        # Failure: a stop away from the goal earns no success reward; max_actions ends it.
        worlds = navbridge.Worlds(world)
        env = navbridge.Env(worlds, episodes, max_actions=1, success_reward=5.0)
        obs = env.reset(0)
        obs, reward, done, info = env.step("stop")
        assert done and reward == 0.0 and info["record"]["discrete"]["success"] == 0.0
        e = episodes[1]
        obs = env.reset(e)
        ids = [c["viewpoint"] for c in obs["candidates"]]
        obs, reward, done, info = env.step(ids.index(e.path[1]))
        assert done and info["record"]["end"] == "max-actions", info["record"]["end"]
        assert abs(reward - (graph.distance(e.path[0], e.path[-1])
                             - graph.distance(e.path[1], e.path[-1]))) < 1e-12
        assert info["action"]["target"] == e.path[1]

        # Bad input names the argument.
        expect_value_error(lambda: env.step(0), "Env.step: action: the episode has ended")
        expect_value_error(lambda: env.reset(7), "Env.reset: episode: index 7 out of range")
        expect_value_error(lambda: env.reset("x"), "Env.reset: episode: expected None")
        expect_value_error(lambda: navbridge.Env(worlds, episodes).step(0),
                           "Env.step: action: call reset() first")
        expect_value_error(lambda: navbridge.Env(worlds, episodes, success_reward=-1),
                           "Env: success_reward")
        expect_value_error(lambda: navbridge.Env(worlds, episodes, max_actions=0),
                           "max_actions")
        expect_value_error(lambda: navbridge.Env(worlds, [], max_actions=3).reset(),
                           "Env.reset: episode: the Env has no episodes")
        env = navbridge.Env(worlds, episodes)
        env.reset()
        expect_value_error(lambda: env.step(99), "step: action")
    finally:
        shutil.rmtree(tmp)
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())

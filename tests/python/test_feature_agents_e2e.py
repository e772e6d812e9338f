"""Agents that see only the features they are sent (issue 24): the shipped MARVAL checkpoint run
three ways takes the same actions on the same episodes:

  1. built in: `--agent marval:CHECKPOINT` (eval renders the views it was trained on);
  2. a cmd: program (docs/examples/marval_agent.py, protocol version 3): its hello asks for
     features, and it acts on the base64 float32 of the step messages alone;
  3. a Python loop on navbridge.Session, acting on the observation dicts' feature bytes;

and, with features looked up in a feature file (`--observations lookup`), built in and as the
cmd: program.

The cmd: run is given the checkpoint's observations explicitly (rendered, semantic features,
configs/render/marval_tiny.yaml, body-camera candidates): a cmd: agent gets nothing implied.

    PYTHONPATH=build/python python3 tests/python/test_feature_agents_e2e.py
"""
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

EPISODES = 6


def paths(run):
    return {r["instr_id"]: (r["discrete_path"], r["end"]) for r in navbridge.read_results(run)}


def main():
    ckpt = os.path.join(L.SOURCE, "agent", "models", "marval_tiny.pt")
    world = os.path.join(L.WORLDS, "house0003")
    episodes = navbridge.world_episodes(world, "val_seen_r2r")[:EPISODES]
    worlds = navbridge.Worlds(world)
    out = tempfile.mkdtemp(prefix="navbridge_feature_agents_")
    try:
        builtin = navbridge.run_eval(worlds, episodes, agent="marval:" + ckpt,
                                     out=os.path.join(out, "builtin"), threads=1)
        policy = navbridge.MarvalPolicy(ckpt)
        views = policy.views
        assert (views["width"], views["height"], views["extractor"]) == (112, 112, "semantic"), views
        agent = "cmd:%s %s %s" % (sys.executable,
                                  os.path.join(L.SOURCE, "docs", "examples", "marval_agent.py"),
                                  ckpt)
        external = navbridge.run_eval(
            worlds, episodes, agent=agent, out=os.path.join(out, "cmd"), threads=1,
            observations="rendered", features=views["extractor"],
            render_config=os.path.join(L.SOURCE, "configs", "render", "marval_tiny.yaml"),
            candidates=views["candidates"])
        want = paths(os.path.join(out, "builtin"))
        got = paths(os.path.join(out, "cmd"))
        assert len(want) == EPISODES, want
        assert got == want, "cmd: agent's paths differ:\n%r\n%r" % (got, want)
        assert external["discrete"]["success"] == builtin["discrete"]["success"], (external,
                                                                                  builtin)
        moves = sum(len(p) - 1 for p, _ in want.values())
        assert moves > EPISODES, "the agent hardly moved: %d moves" % moves

        # In-process, step by step on a Session set up as eval sets up marval:.
        session = navbridge.Session(worlds, episodes[0].scan, agent=policy.agent)
        for e in episodes:
            obs = session.reset(e, seed=1)
            f = obs["features"]
            assert f["source"] == "rendered" and f["size"] == 128, f
            assert isinstance(f["views"], bytes) and len(f["views"]) == 36 * 128 * 4
            assert all(len(c["feature"]) == 128 * 4 for c in obs["candidates"])
            policy.reset({"episode": e.instr_id, "instruction": e.instruction})
            while not session.done:
                session.step(policy.act(session.observation))
            r = session.record()
            assert (r["discrete_path"], r["end"]) == want[e.instr_id], (e.instr_id, r, want)

        # Looked up by the localised node (Sim2Sim): a feature file of the checkpoint's
        # extractor and views, the same paths built in and as a cmd: program.
        feature_file = os.path.join(out, "features.tsv")
        r = subprocess.run([os.path.join(L.BINARY, "bin", "navbridge"), "features", "--world",
                            world, "--extractor", views["extractor"], "--render-config",
                            os.path.join(L.SOURCE, "configs", "render", "marval_tiny.yaml"),
                            "--format", "tsv", "--quiet", "--out", feature_file],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        navbridge.run_eval(worlds, episodes, agent="marval:" + ckpt,
                           out=os.path.join(out, "builtin-lookup"), threads=1,
                           observations="lookup", feature_file=feature_file)
        navbridge.run_eval(worlds, episodes, agent=agent, out=os.path.join(out, "cmd-lookup"),
                           threads=1, observations="lookup", feature_file=feature_file,
                           candidates=views["candidates"])
        lookup_paths = paths(os.path.join(out, "builtin-lookup"))
        assert paths(os.path.join(out, "cmd-lookup")) == lookup_paths, "lookup paths differ"
        assert sum(len(p) - 1 for p, _ in lookup_paths.values()) > EPISODES, lookup_paths

        # What cannot be honoured is refused, naming the option.
        for bad, message in ((dict(observations="lookup"), "--feature-file"),
                             (dict(observations="none"), "needs views"),
                             (dict(observations="pixels"), "--observations")):
            try:
                navbridge.Session(worlds, episodes[0].scan, agent=policy.agent, **bad)
                sys.exit("Session accepted %r" % (bad,))
            except ValueError as err:
                assert message in str(err), (bad, str(err))
        try:
            policy.act({"step": 0, "viewpoint": "x", "heading": 0.0, "elevation": 0.0,
                        "candidates": [], "features": None})
            sys.exit("act without features was accepted")
        except ValueError as err:
            assert "features" in str(err), str(err)
        print("feature agents: %d episodes, %d moves, the same paths three ways" %
              (EPISODES, moves))
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()

"""Python agents in run_eval (docs/python.md, "Python agents"): a Python oracle gives the built-in
oracle's records in teleport and physics mode, with 1 and 2 threads; an exception in the agent
is that episode's error and the run goes on; KeyboardInterrupt stops the run; obs["last"] has the
believed pose only when the noise profile says so; the run folder is a normal one (navbridge
report reads it).

    PYTHONPATH=build/python NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_python_agents.py
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

ROBOT = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
NB = os.path.join(os.path.abspath(L.BINARY), "bin", "navbridge")


class PyOracle:
    """agent/oracle_agent.cpp in Python: the reference only from the episode start it is given."""

    def __init__(self, graphs):
        self.graphs = graphs  # scan -> navbridge.Graph
        self.state = {}  # episode -> (graph, reference, failed, target, last pose)

    def reset(self, start):
        self.state[start["episode"]] = [self.graphs[start["scan"]], start["reference"], set(),
                                        None, None]

    def act(self, obs):
        st = self.state[obs["episode"]]
        graph, ref, failed, target, last = st
        here = (obs["viewpoint"], obs["heading"])
        if target is not None and here == last:
            failed.add(here + (target,))
        st[3] = None
        if not ref or obs["viewpoint"] == ref[-1]:
            return "stop"
        ids = [c["viewpoint"] for c in obs["candidates"]]
        later = [i for i, v in enumerate(ref) if v == obs["viewpoint"]]
        if later and later[-1] + 1 < len(ref):
            nxt = ref[later[-1] + 1]
        else:
            path = graph.shortest_path(obs["viewpoint"], ref[-1])
            if len(path) < 2:
                return "stop"
            nxt = path[1]
        if here + (nxt,) in failed:
            best = graph.distance(obs["viewpoint"], ref[-1])
            nxt = None
            for v in ids:
                d = graph.distance(v, ref[-1])
                if here + (v,) not in failed and d < best:
                    best, nxt = d, v
            if nxt is None:
                return "stop"
        if nxt not in ids:
            return "stop"
        st[3], st[4] = nxt, here
        return ids.index(nxt)


# A run whose agent is slow, to be interrupted by SIGINT: prints "started" at its first call and
# "interrupted" when run_eval raises KeyboardInterrupt.
CTRL_C_CHILD = """
import sys, time
import navbridge
world, out = sys.argv[1], sys.argv[2]
started = []
def slow(obs):
    if not started:
        started.append(1)
        print("started", flush=True)
    time.sleep(0.05)
    return 0 if obs["candidates"] and obs["step"] < 20 else "stop"
episodes = navbridge.world_episodes(world, "val_seen_r2r")
try:
    navbridge.run_eval(navbridge.Worlds(world), episodes * 1, agent=slow, out=out, threads=2,
                       max_actions=20)
    print("finished")
except KeyboardInterrupt:
    print("interrupted")
"""


def comparable(records):
    """The records without what names the agent, keyed by instruction id."""
    out = {}
    for r in records:
        r = dict(r)
        r.pop("agent")
        r.pop("stop_reason", None)  # the built-in oracle explains some stops; Python's cannot
        out[r["instr_id"]] = json.dumps(r, sort_keys=True)
    return out


def main():
    world = os.path.join(L.WORLDS, "house0001")
    episodes = navbridge.world_episodes(world, "val_seen_r2r")[:4]
    tmp = tempfile.mkdtemp(prefix="navbridge_py_agents_")
    try:
        for mode in ("teleport", "physics"):
            worlds = navbridge.Worlds(world, mode=mode, robot="" if mode == "teleport" else ROBOT)
            graphs = {s: worlds.graph(s) for s in worlds.scans()}
            builtin = os.path.join(tmp, mode + "_oracle")
            navbridge.run_eval(worlds, episodes, out=builtin, threads=1)
            for threads in (1, 2):
                run = os.path.join(tmp, "%s_python_%d" % (mode, threads))
                summary = navbridge.run_eval(worlds, episodes, agent=PyOracle(graphs), out=run,
                                             threads=threads)
                assert summary["agent"] == "python:PyOracle", summary
                recs = navbridge.read_results(run)
                assert all(r["agent"] == "python:PyOracle" for r in recs), recs[0]["agent"]
                want = comparable(navbridge.read_results(builtin))
                got = comparable(recs)
                assert sorted(got) == sorted(want), (sorted(got), sorted(want))
                for k in want:
                    assert got[k] == want[k], (mode, threads, k, got[k], want[k])
                with open(os.path.join(run, "run.json")) as f:
                    assert json.load(f)["agent"] == "python:PyOracle"

        # A plain callable; an exception in it fails that episode only, with its type and
        # message, and the run goes on.
        worlds = navbridge.Worlds(world)
        calls = []

        def flaky(obs):
            calls.append(obs["episode"])
            if obs["episode"] == episodes[1].instr_id:
                raise RuntimeError("agent broke at step %d" % obs["step"])
            return "stop"

        run = os.path.join(tmp, "flaky")
        summary = navbridge.run_eval(worlds, episodes, agent=flaky, out=run, allow_errors=True,
                                     threads=2)
        assert summary["agent"] == "python:main.<locals>.flaky", summary["agent"]
        recs = {r["instr_id"]: r for r in navbridge.read_results(run)}
        assert len(recs) == len(episodes)
        bad = recs[episodes[1].instr_id]
        assert bad["end"] == "error", bad["end"]
        assert bad["error"] == "RuntimeError: agent broke at step 0", bad["error"]
        assert bad["discrete"]["success"] == 0.0
        assert all(recs[e.instr_id]["end"] == "stop" for e in episodes if e is not episodes[1])
        assert summary["errored"]["count"] == 1, summary["errored"]
        try:
            navbridge.run_eval(worlds, episodes, agent=flaky, out=os.path.join(tmp, "flaky2"))
            sys.exit("an errored episode without allow_errors did not raise")
        except RuntimeError as err:
            assert "error" in str(err), str(err)

        # A bad answer is that episode's error too, naming what came back.
        run = os.path.join(tmp, "bad_answer")
        navbridge.run_eval(worlds, episodes[:1], agent=lambda obs: 99, out=run, allow_errors=True)
        rec = navbridge.read_results(run)[0]
        assert rec["end"] == "error" and "returned 99 at step 0" in rec["error"], rec["error"]

        # Not an agent at all: ValueError naming the argument.
        try:
            navbridge.run_eval(worlds, episodes, agent=42, out=os.path.join(tmp, "bad"))
            sys.exit("run_eval accepted agent=42")
        except ValueError as err:
            assert "run_eval: agent:" in str(err), str(err)

        # KeyboardInterrupt stops the run: raised from run_eval, nothing more is recorded, no
        # summary, and a resume finishes it.
        class Interrupting:
            armed = True

            def __call__(self, obs):
                if self.armed and obs["episode"] == episodes[2].instr_id:
                    raise KeyboardInterrupt()
                return "stop"

        agent = Interrupting()
        run = os.path.join(tmp, "interrupted")
        try:
            navbridge.run_eval(worlds, episodes, agent=agent, out=run, threads=1)
            sys.exit("KeyboardInterrupt did not stop the run")
        except KeyboardInterrupt:
            pass
        assert not os.path.exists(os.path.join(run, "summary.json"))
        assert len(navbridge.read_results(run)) == 2
        agent.armed = False
        summary = navbridge.run_eval(worlds, episodes, agent=agent, out=run, resume=True)
        assert summary["episodes"] == len(episodes), summary["episodes"]

        # Ctrl-C (SIGINT) while a run with 2 workers is going: run_eval raises KeyboardInterrupt.
        child = subprocess.Popen(
            [sys.executable, "-c", CTRL_C_CHILD, world, os.path.join(tmp, "ctrl_c")],
            stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "started"
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=120)
        assert child.returncode == 0 and out.strip() == "interrupted", (child.returncode, out)
        assert not os.path.exists(os.path.join(tmp, "ctrl_c", "summary.json"))

        # The believed pose in obs["last"]: only when the noise profile lets the agent see it.
        kin = navbridge.Worlds(world, mode="kinematic", robot=ROBOT)
        kgraphs = {sc: kin.graph(sc) for sc in kin.scans()}
        for sees in (True, False):
            profile = os.path.join(tmp, "belief_%s.yaml" % sees)
            with open(profile, "w") as f:
                f.write("name: belief\nlocalisation:\n  position_sigma_m: 0.2\n"
                        "  yaw_sigma_deg: 5\n  agent_sees_belief: %s\n"
                        % ("true" if sees else "false"))
            lasts = []

            class Watching(PyOracle):
                def act(self, obs):
                    if obs["last"] is not None:
                        lasts.append(obs["last"])
                    return PyOracle.act(self, obs)

            navbridge.run_eval(kin, episodes[:2], agent=Watching(kgraphs),
                               out=os.path.join(tmp, "belief_%s" % sees), noise=profile,
                               threads=1, allow_errors=True)
            assert lasts
            for last in lasts:
                if not sees:
                    assert last["believed"] is None, last
                    continue
                b, p = last["believed"], last["pose"]
                assert len(b) == 4 and b != p, last
                assert ((b[0] - p[0]) ** 2 + (b[1] - p[1]) ** 2) ** 0.5 <= 3 * 0.2 * 2 ** 0.5 + 1e-9

        # The run folder is a normal one: navbridge report reads it.
        r = subprocess.run([NB, "report", "--quiet", os.path.join(tmp, "flaky")],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        html = open(os.path.join(tmp, "flaky", "report", "index.html"), encoding="utf-8").read()
        assert "python:main.&lt;locals&gt;.flaky" in html or "python:main.<locals>.flaky" in html
    finally:
        shutil.rmtree(tmp)
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())

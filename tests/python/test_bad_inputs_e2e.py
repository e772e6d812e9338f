"""Issue 26's corpus of bad inputs and faults, CLI and Python, as one table.

Every row must end in a named error (exit 2, the file, option or field named on stderr) or in a
run whose bad episode failed with its reason recorded (episodes.jsonl, summary.json and the
terminal), the rest of the run intact. A row fails when its command aborts, dies of a signal,
hangs past its timeout, prints a raw library message (`terminate called`, an assertion, a JSON
library exception, a Python traceback), loses a record, or exits 0 with errored episodes.

    PYTHONPATH=build/python python3 tests/python/test_bad_inputs_e2e.py [ROW_ID_REGEX]

Python rows run in a child interpreter (`this_file --py NAME DIR`), so an abort in the module
is seen as a signal death of the child, not of this script.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import r2r_loop as L  # noqa: E402

SOURCE = os.path.abspath(L.SOURCE)
BINARY = os.path.abspath(L.BINARY)
NB = os.path.join(BINARY, "bin", "navbridge")
PYDIR = os.path.join(BINARY, "python")
WORLDS = os.path.join(SOURCE, "worlds")
W1 = os.path.join(WORLDS, "house0001")
W2 = os.path.join(WORLDS, "house0002")
ROBOTS = os.path.join(SOURCE, "configs", "robots")
VLNCE = os.path.join(ROBOTS, "vlnce.yaml")
FETCH = os.path.join(ROBOTS, "fetch.yaml")
PLANNER = os.path.join(SOURCE, "configs", "planner", "rrtconnect.yaml")
NOISE = os.path.join(SOURCE, "configs", "noise", "locobot.yaml")
RENDER_CONFIG = os.path.join(SOURCE, "configs", "render", "default.yaml")
MARVAL = os.path.join(SOURCE, "agent", "models", "marval_tiny.pt")
W1_SET = os.path.join(W1, "episodes", "val_seen_r2r.json")
TIMEOUT = 60  # seconds per command

# Output that is never an acceptable way for a command to end.
RAW = [
    (re.compile(r"terminate called"), "terminate called"),
    (re.compile(r"Assertion .* failed|Assertion failed|assertion failed", re.I), "assertion"),
    (re.compile(r"Traceback \(most recent call last\)"), "Python traceback"),
    (re.compile(r"bad_alloc"), "bad_alloc"),
    (re.compile(r"Segmentation fault|core dumped"), "segfault"),
    (re.compile(r"\[json\.exception|type_error\.\d+|parse_error\.\d+|out_of_range\.\d+"),
     "raw JSON library message"),
    (re.compile(r"basic_string|std::(length_error|out_of_range|invalid_argument|logic_error)|"
                r"\bstoi\b|\bstod\b|\bstoul\b|vector::_M|cv::Exception|OpenCV\(.*\) "),
     "raw C++ library message"),
    (re.compile(r"AddressSanitizer|UndefinedBehaviorSanitizer|runtime error:"), "sanitizer"),
]


class Fail(Exception):
    pass


class Result:
    def __init__(self, argv, rc, out, err, seconds, timed_out):
        self.argv, self.rc, self.out, self.err = argv, rc, out, err
        self.seconds, self.timed_out = seconds, timed_out

    @property
    def text(self):
        return self.err + "\n" + self.out

    def excerpt(self, n=400):
        t = (self.err.strip() or self.out.strip()).replace("\n", " | ")
        return t[:n] + ("..." if len(t) > n else "")


def env():
    e = dict(os.environ)
    e["PYTHONPATH"] = PYDIR + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.setdefault("OMP_NUM_THREADS", "1")
    return e


def run(argv, timeout=TIMEOUT, cwd=None):
    """Runs argv (a list; str or bytes items, never a shell) in its own process group."""
    t0 = time.time()
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         stdin=subprocess.DEVNULL, cwd=cwd, env=env(), start_new_session=True)
    timed_out = False
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except OSError:
            pass
        out, err = p.communicate()
    return Result(argv, p.returncode, out.decode("utf-8", "replace"),
                  err.decode("utf-8", "replace"), time.time() - t0, timed_out)


def nb(*args):
    return [NB] + [a if isinstance(a, bytes) else str(a) for a in args]


def crash_of(res):
    """Why the result is an abort, hang or raw library message; None when it is not."""
    if res.timed_out:
        return "hung: killed after %d s" % TIMEOUT
    if res.rc < 0:
        return "died of signal %d (%s)" % (-res.rc, signal.Signals(-res.rc).name)
    if res.rc in (134, 139):
        return "exit %d (abort/segfault)" % res.rc
    for rx, what in RAW:
        m = rx.search(res.text)
        if m:
            return "%s in output: %r" % (what, res.text[max(0, m.start() - 80):m.end() + 80])
    return None


# --- files the rows set up ------------------------------------------------------------------

def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    return path


def load_json(path):
    with open(path) as f:
        return json.load(f)


def episodes_file(t, name, edit=None, n=2, source=W1_SET):
    """The first n records of house0001's val_seen_r2r, edited by edit(records)."""
    recs = load_json(source)[:n]
    if edit:
        edit(recs)
    return write(os.path.join(t, name), json.dumps(recs))


def robot_file(t, name="robot.yaml", base=VLNCE, **fields):
    text = open(base).read()
    for k, v in fields.items():
        text, count = re.subn(r"(?m)^%s:.*$" % k, "%s: %s" % (k, v), text)
        if not count:
            text += "%s: %s\n" % (k, v)
    return write(os.path.join(t, name), text)


def planner_file(t, **fields):
    text = open(PLANNER).read()
    for k, v in fields.items():
        text = re.sub(r"(?m)^%s:.*$" % k, "%s: %s" % (k, v), text)
    return write(os.path.join(t, "planner.yaml"), text)


def world_copy(t, name="w", edit_yaml=None, edit_graph=None, src=W1):
    dst = os.path.join(t, name)
    shutil.copytree(src, dst)
    if edit_yaml:
        p = os.path.join(dst, "world.yaml")
        write(p, edit_yaml(open(p, "rb").read()))
    if edit_graph:
        p = os.path.join(dst, "connectivity.json")
        g = load_json(p)
        edit_graph(g)
        write(p, json.dumps(g))
    return dst


def whitespace_gzip(path, size=3_000_000):
    """A single-member gzip file of `size` bytes holding nothing but spaces (~660 MB inflated)."""
    co = zlib.compressobj(1, zlib.DEFLATED, 31)
    chunk = b" " * (8 << 20)
    n = 0
    with open(path, "wb") as f:
        while n < size:
            c = co.compress(chunk)
            f.write(c)
            n += len(c)
        f.write(co.flush())
    return path


AGENT = r'''
"""A protocol-2 agent playing the oracle, misbehaving in the episodes named (ALL: every one).
    agent.py MODE [EPISODE...]   MODE: ok crash crashlater badutf8 longutf8 extra wrongstep
                                       garbage slow
    agent.py fork PIDFILE        the oracle, after forking a sleeper; its pid goes to PIDFILE
"""
import json, subprocess, sys, time
mode = sys.argv[1]
bad = set(sys.argv[2:])
if mode == "fork":
    helper = subprocess.Popen(["sleep", "3600"], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL)
    with open(sys.argv[2], "a") as f:
        f.write("%d\n" % helper.pid)
    bad = set()
reference, episode = [], ""
def send(raw):
    sys.stdout.buffer.write(raw)
    sys.stdout.flush()
for line in sys.stdin.buffer:
    msg = json.loads(line)
    if msg["type"] == "hello":
        send((json.dumps({"type": "hello", "protocol": 2, "name": "bad", "reference": True})
              + "\n").encode())
        continue
    if msg["type"] == "reset":
        reference, episode = msg.get("reference", []), msg["episode"]
        continue
    if msg["type"] != "step":
        continue
    here = msg["viewpoint"]
    ids = [c["viewpoint"] for c in msg["candidates"]]
    action = "stop"
    if here in reference and here != reference[-1]:
        k = len(reference) - 1 - reference[::-1].index(here)
        if reference[k + 1] in ids:
            action = ids.index(reference[k + 1])
    reply = (json.dumps({"action": action}) + "\n").encode()
    hit = "ALL" in bad or episode in bad
    if hit and mode == "crash":
        sys.exit(3)
    if hit and mode == "crashlater" and msg["step"] >= 1:
        sys.exit(3)
    if hit and mode == "badutf8":
        send(b"\xff\xfe not utf-8 \xc3\n")
        continue
    if hit and mode == "longutf8":
        send(("x" + "\u00e9" * 300 + "\n").encode())   # valid UTF-8, not JSON, long
        continue
    if hit and mode == "garbage":
        send(b"this is not json\n")
        continue
    if hit and mode == "extra":
        send(reply + reply)        # one reply too many: would answer the next step
        continue
    if hit and mode == "wrongstep":
        reply = (json.dumps({"action": action, "step": msg["step"] + 7}) + "\n").encode()
    if mode == "slow":
        time.sleep(0.25)
    send(reply)
'''


def agent(t, *args):
    path = os.path.join(t, "agent.py")
    if not os.path.exists(path):
        write(path, AGENT)
    return "cmd@20:" + " ".join([sys.executable, path] + list(args))


def teleport(out, *extra, episodes=None, n=2):
    src = ["--episodes", episodes] if episodes else ["--episode-set", "val_seen_r2r"]
    return nb("eval", "--world", W1, *src, "--mode", "teleport", "--max-episodes", n, "--quiet",
              "--out", out, *extra)


def kinematic(out, *extra, robot=VLNCE, world=W1, n=1, episodes=None):
    src = ["--episodes", episodes] if episodes else ["--episode-set", "val_seen_r2r"]
    return nb("eval", "--world", world, *src, "--mode", "kinematic", "--robot", robot,
              "--max-episodes", n, "--quiet", "--threads", 1, "--out", out, *extra)


def must_run(argv):
    r = run(argv)
    if r.rc != 0:
        raise Fail("set-up command failed (%s): %s" % (r.rc, r.excerpt()))
    return r


def records(out):
    path = os.path.join(out, "episodes.jsonl")
    if not os.path.exists(path):
        raise Fail("no %s" % path)
    recs = []
    with open(path, "rb") as f:
        for k, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                recs.append(json.loads(line))
            except ValueError:
                raise Fail("%s: line %d is not JSON: %r" % (path, k, line[:120]))
    return recs


# --- expectations ---------------------------------------------------------------------------

class Named:
    """Exit 2, every regex found on stderr (stdout accepted too); `unchanged` files keep their
    bytes (and a link its target's), `absent` paths are not created."""

    def __init__(self, *patterns, unchanged=(), absent=()):
        self.patterns, self.unchanged, self.absent = patterns, unchanged, absent

    def before(self, t):
        self.snap = {}
        for p in self.unchanged:
            p = p.format(t=t)
            self.snap[p] = open(p, "rb").read() if os.path.isfile(p) else snapshot_dir(p)

    def check(self, t, res):
        if res.rc != 2:
            raise Fail("exit %s, expected 2 (named input error): %s" % (res.rc, res.excerpt()))
        for pat in self.patterns:
            if not re.search(pat.format(t=re.escape(t)), res.text):
                raise Fail("exit 2 but %r not in the message: %s" % (pat, res.excerpt()))
        for p, data in self.snap.items():
            now = open(p, "rb").read() if os.path.isfile(p) else snapshot_dir(p)
            if now != data:
                raise Fail("%s was changed" % p)
        for p in self.absent:
            if os.path.lexists(p.format(t=t)):
                raise Fail("%s was created by a refused command" % p.format(t=t))


def snapshot_dir(p):
    if not os.path.exists(p):
        return None
    out = {}
    for root, _, files in os.walk(p):
        for f in files:
            q = os.path.join(root, f)
            out[os.path.relpath(q, p)] = open(q, "rb").read()
    return out


class Failed:
    """A run that finished with `errored` episodes ended `end: error` and their reason; exit 1
    (0 with --allow-errors), every other record present, the summary counting them, the reason
    printed on the terminal."""

    def __init__(self, out, reason, errored=None, total=None, rc=1, terminal=True):
        self.out, self.reason, self.errored, self.total = out, reason, errored, total
        self.rc, self.terminal = rc, terminal

    def before(self, t):
        pass

    def check(self, t, res):
        out = self.out.format(t=t)
        if res.rc != self.rc:
            raise Fail("exit %s, expected %s (%s): %s" % (res.rc, self.rc,
                       "errored episodes" if self.rc else "--allow-errors", res.excerpt()))
        check_failed_run(out, self.reason, self.errored, self.total)
        if self.terminal and not re.search(self.reason, res.text):
            raise Fail("the reason %r is not printed: %s" % (self.reason, res.excerpt()))


def check_failed_run(out, reason, errored=None, total=None):
    recs = records(out)
    if total is not None and len(recs) != total:
        raise Fail("%d records, expected %d" % (len(recs), total))
    bad = [r for r in recs if r.get("end") == "error"]
    if not bad:
        raise Fail("no record ends with end: error (ends: %s)" % sorted({r.get("end") for r in recs}))
    if errored is not None and len(bad) != errored:
        raise Fail("%d errored records, expected %d" % (len(bad), errored))
    for r in bad:
        if not re.search(reason, r.get("error") or ""):
            raise Fail("%s: error %r does not match %r" % (r.get("instr_id"), r.get("error"), reason))
        d = r.get("discrete") or {}
        if d.get("success") not in (0, 0.0):
            raise Fail("%s errored but scores discrete success %r" % (r["instr_id"], d.get("success")))
    s = load_json(os.path.join(out, "summary.json"))
    if (s.get("errored") or {}).get("count") != len(bad):
        raise Fail("summary errored.count %r, records have %d" % (s.get("errored"), len(bad)))
    if s.get("episodes") != len(recs):
        raise Fail("summary episodes %r, records %d" % (s.get("episodes"), len(recs)))
    return recs, bad, s


class Check:
    """A custom check(t, res), raising Fail."""

    def __init__(self, fn):
        self.fn = fn

    def before(self, t):
        pass

    def check(self, t, res):
        self.fn(t, res)


class PyRaises:
    """The Python child reports that the call raised `exc` (a regex) with a message matching
    every pattern (the module's ValueError for bad input: its file and field)."""

    def __init__(self, exc, *patterns):
        self.exc, self.patterns = exc, patterns

    def before(self, t):
        pass

    def check(self, t, res):
        got = py_result(res)
        if not got.get("raised"):
            raise Fail("did not raise (returned %r)" % got.get("returned"))
        if not re.fullmatch(self.exc, got["raised"]):
            raise Fail("raised %s, expected %s: %s" % (got["raised"], self.exc, got["message"][:300]))
        for pat in self.patterns:
            if not re.search(pat.format(t=re.escape(t)), got["message"]):
                raise Fail("%s %r does not match %r" % (got["raised"], got["message"][:300], pat))


def py_result(res):
    if res.rc != 0:
        raise Fail("Python child exit %s: %s" % (res.rc, res.excerpt()))
    m = re.search(r"^RESULT (.*)$", res.out, re.M)
    if not m:
        raise Fail("Python child printed no RESULT: %s" % res.excerpt())
    return json.loads(m.group(1))


# --- Python children ------------------------------------------------------------------------

def py_call(fn):
    try:
        got = fn()
        print("RESULT " + json.dumps({"returned": repr(got)[:200]}))
    except Exception as e:  # noqa: BLE001  (reported to the parent)
        print("RESULT " + json.dumps({"raised": type(e).__name__, "message": str(e)}))


def py_score_empty(t, which):
    import navbridge
    g = navbridge.Worlds(W1).graph("house0001")
    path = load_json(W1_SET)[0]["path"]
    py_call(lambda: g.score([], path) if which == "reference" else g.score(path, []))


def py_run_eval(t, agent_spec, threads="2", n="4", **kw):
    import navbridge
    worlds = navbridge.Worlds(W1)
    eps = navbridge.world_episodes(W1, "val_seen_r2r")[:int(n)]
    py_call(lambda: navbridge.run_eval(worlds, eps, agent=agent_spec, out=os.path.join(t, "run"),
                                       threads=int(threads), **kw))


def py_worlds(t, path, *args):
    import navbridge
    kw = {}
    if args:
        kw = {"mode": args[0], "robot": args[1]}
    py_call(lambda: navbridge.Worlds(path, **kw))


def py_load_episodes(t, path):
    import navbridge
    py_call(lambda: navbridge.load_episodes(path))


def py_load_robot(t, path):
    import navbridge
    py_call(lambda: navbridge.load_robot(path))


def py_session(t, max_actions):
    import navbridge
    worlds = navbridge.Worlds(W1)
    e = navbridge.world_episodes(W1, "val_seen_r2r")[0]
    py_call(lambda: navbridge.Session(worlds, e.scan, max_actions=int(max_actions)).reset(e, seed=1))


def py_run_eval_opt(t, name, value):
    import navbridge
    worlds = navbridge.Worlds(W1)
    eps = navbridge.world_episodes(W1, "val_seen_r2r")[:2]
    py_call(lambda: navbridge.run_eval(worlds, eps, out=os.path.join(t, "run"),
                                       **{name: json.loads(value)}))


def py_mattersim(t, what):
    import MatterSim
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(WORLDS)
    sim.setRenderingEnabled(False)
    sim.setDiscretizedViewingAngles(True)
    sim.setCameraResolution(64, 48)
    sim.setCameraVFOV(0.8)

    def go():
        if what == "batch0":
            sim.setBatchSize(0)
            sim.initialize()
            return sim.getState()
        if what == "batchhuge":
            sim.setBatchSize(10 ** 9)
            sim.initialize()
            sim.newRandomEpisode(["house0001"] * 10 ** 9)
            return None
        sim.setBatchSize(1)
        sim.initialize()
        e = load_json(W1_SET)[0]
        if what == "heading_inf":
            return sim.newEpisode(["house0001"], [e["path"][0]], [float("inf")], [0.0])
        if what == "embody_bad_robot":
            sim.setEmbodiment("kinematic", robot_file(t, radius_m="1e9"))
            return sim.newEpisode(["house0001"], [e["path"][0]], [0.0], [0.0])
        if what == "embody_max_actions":
            sim.setEmbodiment("kinematic", VLNCE, None, 0)
            return sim.newEpisode(["house0001"], [e["path"][0]], [0.0], [0.0])
        raise SystemExit("unknown " + what)
    py_call(go)


PY = {f.__name__: f for f in (py_score_empty, py_run_eval, py_worlds, py_load_episodes,
                              py_load_robot, py_session, py_run_eval_opt, py_mattersim)}


def py(name, *args):
    return [sys.executable, os.path.abspath(__file__), "--py", name, "{t}"] + [str(a) for a in args]


# --- the custom rows ------------------------------------------------------------------------

def check_errored_scored(t, res):
    """Every episode errored: exit 1, the message on the terminal (not only an outcome count),
    scored as failures with NE from the start (never 0.0)."""
    if res.rc != 1:
        raise Fail("exit %s with every episode errored, expected 1: %s" % (res.rc, res.excerpt()))
    if not re.search(r"exited with status 3", res.err):
        raise Fail("stderr does not show the agent's error message: %s" % res.excerpt())
    recs, bad, s = check_failed_run(os.path.join(t, "run"), r"exited with status 3", 3, 3)
    for r in bad:
        for kind in ("discrete", "continuous"):
            ne = (r.get(kind) or {}).get("navigation_error")
            if ne is None or ne <= 0.5:
                raise Fail("%s: errored %s navigation_error %r (expected NE from the start)"
                           % (r["instr_id"], kind, ne))
    if not (s["discrete"].get("navigation_error") or 0) > 0.5:
        raise Fail("summary discrete NE %r averages errored episodes as 0"
                   % s["discrete"].get("navigation_error"))


def check_errored_later(t, res):
    """The agent dies after its first move: NE from the last true pose, TL so far."""
    if res.rc != 1:
        raise Fail("exit %s, expected 1: %s" % (res.rc, res.excerpt()))
    recs, bad, s = check_failed_run(os.path.join(t, "run"), r"exited with status 3", 2, 2)
    for r in bad:
        if len(r.get("discrete_path") or []) < 2:
            raise Fail("%s: the first move was lost (discrete_path %r)" % (r["instr_id"],
                                                                            r.get("discrete_path")))
        c = r.get("continuous") or {}
        if not (c.get("trajectory_length") or 0) > 0:
            raise Fail("%s: trajectory_length %r after a move" % (r["instr_id"],
                                                                  c.get("trajectory_length")))
        if c.get("navigation_error") is None:
            raise Fail("%s: continuous NE is null" % r["instr_id"])


def check_allow_errors(t, res):
    """--allow-errors: exit 0, the errors still shown, counted in the summary and listed in the
    report."""
    if res.rc != 0:
        raise Fail("exit %s with --allow-errors, expected 0: %s" % (res.rc, res.excerpt()))
    if not re.search(r"exited with status 3", res.err):
        raise Fail("stderr does not show the errors with --allow-errors: %s" % res.excerpt())
    out = os.path.join(t, "run")
    check_failed_run(out, r"exited with status 3", 3, 3)
    r = run(nb("report", "--quiet", out))
    why = crash_of(r)
    if why or r.rc != 0:
        raise Fail("report: exit %s %s: %s" % (r.rc, why or "", r.excerpt()))
    html = open(os.path.join(out, "report", "index.html"), encoding="utf-8").read()
    if "exited with status 3" not in html or not re.search(r"errored", html, re.I):
        raise Fail("report/index.html does not list the errored episodes and their messages")


def blank_line_setup(t):
    out = os.path.join(t, "run")
    must_run(teleport(out, "--agent", "random", "--seed", 3, n=3))
    p = os.path.join(out, "episodes.jsonl")
    lines = open(p, "rb").read().split(b"\n")
    write(os.path.join(t, "before.jsonl"), b"\n".join(lines))
    write(p, b"\n".join(lines[:1] + [b"", b"   "] + lines[1:]))


def check_resume_blank(t, res):
    """Blank lines are skipped, every complete record after them kept as it was (a random
    agent would redo them differently), only the missing episodes run."""
    if res.rc != 0:
        raise Fail("resume over blank lines: exit %s: %s" % (res.rc, res.excerpt()))
    before = {json.loads(l)["instr_id"]: json.loads(l)
              for l in open(os.path.join(t, "before.jsonl"), "rb") if l.strip()}
    after = {r["instr_id"]: r for r in records(os.path.join(t, "run"))}
    if len(after) != 5:
        raise Fail("%d records after the resume, expected 5" % len(after))
    for k, r in before.items():
        if after.get(k) != r:
            raise Fail("record %s was rerun or changed by the resume" % k)


def check_sr0_flagged(t, res):
    """fetch on house0002: goals unreachable for the body; SR 0 with NE < 3 m flagged in the
    table, summary and report; unreachable episodes count as failures in every mean."""
    if res.rc != 0:
        raise Fail("exit %s: %s" % (res.rc, res.excerpt()))
    out = os.path.join(t, "run")
    recs = records(out)
    s = load_json(os.path.join(out, "summary.json"))
    flagged = [r for r in recs if (r.get("continuous") or {}).get("navigation_error_euclidean")]
    sr0 = [r for r in flagged if r["continuous"].get("success") == 0
           and (r["continuous"].get("navigation_error") or 99) < 3]
    if not sr0:
        raise Fail("set-up: no SR 0 / NE < 3 m episode in this run (fixture changed?)")
    if "SR 0 with NE < 3 m" not in res.out + res.err:
        raise Fail("the CLI table does not flag SR 0 with NE < 3 m")
    got = s.get("continuous_ne_euclidean", {}).get("sr0_ne_below_3m", {}).get("count")
    if got != len(sr0):
        raise Fail("summary sr0_ne_below_3m.count %r, records %d" % (got, len(sr0)))
    if s.get("unreachable", {}).get("continuous") != len(flagged):
        raise Fail("summary unreachable.continuous %r, records %d" % (s.get("unreachable"), len(flagged)))
    for m in ("success", "spl", "ndtw"):
        mean = sum((r["continuous"].get(m) or 0.0) for r in recs) / len(recs)
        if abs(mean - s["continuous"][m]) > 1e-9:
            raise Fail("summary continuous %s %r is not the mean over every episode (%r)"
                       % (m, s["continuous"][m], mean))
    r = run(nb("report", "--quiet", out))
    why = crash_of(r)
    if why or r.rc != 0:
        raise Fail("report: exit %s %s: %s" % (r.rc, why or "", r.excerpt()))
    html = open(os.path.join(out, "report", "index.html"), encoding="utf-8").read()
    if not re.search(r"SR 0 with NE &lt; 3 m|SR 0 with NE < 3 m|straight-line", html):
        raise Fail("report/index.html does not flag the straight-line NEs / SR 0 with NE < 3 m")


def sr0_setup(t):
    def keep(recs):
        recs[:] = [r for r in recs if r["path_id"] in (200044, 200049)]
    episodes_file(t, "eps.json", keep, n=1000, source=os.path.join(W2, "episodes", "val_seen_r2r.json"))


def check_concurrent(t, res):
    """A slow shard holds the folder; a fast one into the same --out is refused at once, and
    an identical --resume is refused too; the slow one loses nothing."""
    out = os.path.join(t, "run")
    slow = subprocess.Popen(teleport(out, "--shard", "0/2", "--agent", agent(t, "slow"),
                                     "--threads", 1, n=3),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, env=env())
    try:
        deadline = time.time() + 20
        while not os.path.exists(os.path.join(out, "run.json")) and time.time() < deadline:
            time.sleep(0.05)
        fast = run(teleport(out, "--shard", "1/2", "--resume", n=3))
        again = run(teleport(out, "--shard", "0/2", "--agent", agent(t, "slow"), "--threads", 1,
                             "--resume", n=3))
        so, se = slow.communicate(timeout=TIMEOUT)
    finally:
        if slow.poll() is None:
            os.killpg(slow.pid, signal.SIGKILL)
            slow.wait()
    for name, r in (("second shard", fast), ("identical --resume", again)):
        why = crash_of(r)
        if why:
            raise Fail("%s: %s" % (name, why))
        if r.rc != 2 or not re.search(r"in use by another navbridge process", r.text):
            raise Fail("%s into a folder in use: exit %s: %s" % (name, r.rc, r.excerpt()))
    if slow.returncode != 0:
        raise Fail("the slow shard exit %s: %s" % (slow.returncode, se.decode(errors="replace")[-300:]))
    recs = records(out)
    if len(recs) != 3 or any(r.get("end") == "error" for r in recs):
        raise Fail("the slow shard has %d records (expected 3), ends %s"
                   % (len(recs), [r.get("end") for r in recs]))


def fork_setup(t):
    write(os.path.join(t, "pids"), "")


def check_fork(t, res):
    if res.rc != 0:
        raise Fail("exit %s: %s" % (res.rc, res.excerpt()))
    pids = [int(x) for x in open(os.path.join(t, "pids")).read().split()]
    if not pids:
        raise Fail("the agent never forked (set-up)")
    deadline = time.time() + 5
    alive = pids
    while alive and time.time() < deadline:
        alive = [p for p in pids if pid_alive(p)]
        time.sleep(0.1)
    for p in alive:
        try:
            os.kill(p, signal.SIGKILL)
        except OSError:
            pass
    if alive:
        raise Fail("the agent's forked children %s outlived the run" % alive)
    check_all_ok(os.path.join(t, "run"), 2)


def pid_alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def check_all_ok(out, n):
    recs = records(out)
    if len(recs) != n or any(r.get("end") == "error" for r in recs):
        raise Fail("%d records (expected %d), ends %s" % (len(recs), n, [r.get("end") for r in recs]))


def check_resume_cut(t, res):
    if res.rc != 0:
        raise Fail("resume after a cut last line: exit %s: %s" % (res.rc, res.excerpt()))
    recs = records(os.path.join(t, "run"))
    full = records(os.path.join(t, "full"))
    if [r["instr_id"] for r in recs] != [r["instr_id"] for r in full]:
        raise Fail("records %s, uninterrupted run %s" % ([r["instr_id"] for r in recs],
                                                         [r["instr_id"] for r in full]))


def cut_setup(t):
    must_run(teleport(os.path.join(t, "full"), n=4))
    out = os.path.join(t, "run")
    must_run(teleport(out, n=4))
    p = os.path.join(out, "episodes.jsonl")
    data = open(p, "rb").read()
    write(p, data[:-40])  # the last line cut short, as by a kill


def bad_middle_setup(t):
    out = os.path.join(t, "run")
    must_run(teleport(out, n=4))
    p = os.path.join(out, "episodes.jsonl")
    lines = open(p, "rb").read().split(b"\n")
    lines[1] = lines[1][:50]  # line 2 of 4 damaged in the middle
    write(p, b"\n".join(lines))


def symlink_setup(t):
    out = os.path.join(t, "run")
    must_run(teleport(out, n=2))
    os.rename(os.path.join(out, "episodes.jsonl"), os.path.join(t, "target.jsonl"))
    os.symlink(os.path.join(t, "target.jsonl"), os.path.join(out, "episodes.jsonl"))


def not_run_setup(t):
    write(os.path.join(t, "run", "episodes.jsonl"), '{"instr_id": "1_0", "score": 3}\n')


def not_run_with_runjson_setup(t):
    out = os.path.join(t, "run")
    must_run(teleport(out, n=2))
    write(os.path.join(out, "episodes.jsonl"),
          '{"instr_id": "1_0", "score": 3}\n{"hello": "world"}\n')


def base_run(t, *extra, kin=False):
    out = os.path.join(t, "run")
    must_run(kinematic(out, *extra) if kin else teleport(out, *extra))


def merge_setup(t):
    for i in range(2):
        must_run(teleport(os.path.join(t, "s%d" % i), "--shard", "%d/2" % i, n=4))
    must_run(teleport(os.path.join(t, "existing"), "--agent", "random", n=2))


def report_setup(t):
    out = os.path.join(t, "run")
    must_run(teleport(out, n=2))
    write(os.path.join(t, "pictures", "holiday.png"), "mine")
    os.makedirs(os.path.join(out, "report"))
    os.symlink(os.path.join(t, "pictures"), os.path.join(out, "report", "images"))


def check_report_link(t, res):
    if open(os.path.join(t, "pictures", "holiday.png")).read() != "mine":
        raise Fail("report deleted or changed the symlink target's files")
    n = Named(r"report/images.*symbolic link|symbolic link.*report/images")
    n.before(t)
    n.check(t, res)


def gzip_setup(t):
    whitespace_gzip(os.path.join(t, "ws.json.gz"))


def utf8_world_setup(t):
    world_copy(t, edit_yaml=lambda y: y.replace(b"name: house0001", b"name: house_\xff\xfe"))


def utf8_robot_setup(t):
    write(os.path.join(t, "robot.yaml"),
          open(VLNCE, "rb").read().replace(b"name: vlnce", b"name: vl\xffnce"))


def utf8_episodes_setup(t):
    recs = load_json(W1_SET)[:2]
    raw = json.dumps(recs).encode()
    raw = raw.replace(recs[0]["path"][-1].encode(), recs[0]["path"][-1].encode()[:-2] + b"\xff\xfe", 1)
    write(os.path.join(t, "eps.json"), raw)


def utf8_instruction_setup(t):
    recs = load_json(W1_SET)[:2]
    raw = json.dumps(recs).encode().replace(b"Walk", b"W\xe9lk", 1)  # latin-1, not UTF-8
    write(os.path.join(t, "eps.json"), raw)


def utf8_dir_setup(t):
    os.symlink(W1, os.fsencode(os.path.join(t, "w")) + b"\xff")


def pose_setup(t):
    def edit(g):
        g[3]["pose"][3] = 1e308
    world_copy(t, edit_graph=edit)


def pose_nan_setup(t):
    world_copy(t, edit_yaml=None)
    p = os.path.join(t, "w", "connectivity.json")
    g = load_json(p)
    text = json.dumps(g)
    first = g[3]["pose"]
    # 1e400 is infinity as a double: strict JSON, out of range
    text = text.replace(json.dumps(first), json.dumps(first[:3]) [:-1] + ", 1e400" +
                        json.dumps(first[4:]).replace("[", ", ", 1), 1)
    write(p, text)


def connectivity_empty_setup(t):
    world_copy(t)
    write(os.path.join(t, "w", "connectivity.json"), "")


def hop(recs):
    recs[0]["path"] = [recs[0]["path"][0], recs[0]["path"][-1]]


ROWS = []


def row(id, bullet, cmd, expect, setup=None):
    ROWS.append({"id": id, "bullet": bullet, "cmd": cmd, "expect": expect, "setup": setup})


T = "{t}"
RUN = "{t}/run"
B_SUCCESS = "Failures that look like successes"
B_KILL = "One bad episode kills the run"
B_RANGE = "Every option gets a range, every size a limit, every failure a named error"
B_PHYS = "Physical ranges for every number, and the protocol detects a desync"
B_MINE = "found the same way (not in the issue)"

# Failures that look like successes
row("errored-all-exit1", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", agent(t, "crash", "ALL"), "--threads", 1, n=3),
    Check(check_errored_scored))
row("errored-all-allow-errors", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", agent(t, "crash", "ALL"), "--threads", 1, "--allow-errors", n=3),
    Check(check_allow_errors))
row("errored-after-a-move", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", agent(t, "crashlater", "ALL"), "--threads", 1, n=2),
    Check(check_errored_later))
row("errored-kinematic-exit1", B_SUCCESS,
    lambda t: kinematic(RUN, "--agent", agent(t, "crashlater", "ALL"), n=1),
    Failed(RUN, r"exited with status 3", errored=1, total=1))
row("sr0-ne-below-3m-flagged", B_SUCCESS,
    lambda t: kinematic(RUN, robot=FETCH, world=W2, episodes=os.path.join(t, "eps.json"), n=100),
    Check(check_sr0_flagged), setup=sr0_setup)
row("marval-render-config-conflict", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", "marval:" + MARVAL, "--render", "--render-config",
                       RENDER_CONFIG, n=1),
    Named(r"marval_tiny\.pt", r"--render-config"))
row("marval-features-conflict", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", "marval:" + MARVAL, "--render", "--features", "builtin", n=1),
    Named(r"marval_tiny\.pt", r"--features"))
row("concurrent-writers", B_SUCCESS, None, Check(check_concurrent))
row("duplicate-instr-ids", B_SUCCESS,
    lambda t: nb("eval", "--world", W1, "--episode-set", "val_seen_r2r", "--episodes",
                 os.path.join(t, "copy.json"), "--mode", "teleport", "--quiet", "--out", RUN),
    Named(r"instr_id \S+: is also in", r"copy\.json", r"val_seen_r2r\.json", absent=[RUN]),
    setup=lambda t: episodes_file(t, "copy.json", n=3))
row("duplicate-instr-ids-two-files", B_SUCCESS,
    lambda t: nb("eval", "--world", W1, "--episodes", os.path.join(t, "a.json"), "--episodes",
                 os.path.join(t, "b.json"), "--mode", "teleport", "--quiet", "--out", RUN),
    Named(r"b\.json: instr_id \S+", r"is also in .*a\.json", absent=[RUN]),
    setup=lambda t: (episodes_file(t, "a.json", n=2), episodes_file(t, "b.json", n=3)))
row("duplicate-instr-ids-within-file", B_SUCCESS,
    lambda t: teleport(RUN, episodes=os.path.join(t, "dup.json")),
    Named(r"dup\.json", r"duplicate|instr_id", absent=[RUN]),
    setup=lambda t: episodes_file(t, "dup.json", lambda r: r.append(dict(r[0])), n=2))
for field, args in (("agent", ["--agent", "random"]), ("seed", ["--seed", "7"]),
                    ("mode", ["--mode", "kinematic", "--robot", VLNCE]),
                    ("max_actions", ["--max-actions", "5"])):
    row("resume-different-" + field, B_SUCCESS,
        (lambda a: lambda t: nb("eval", "--world", W1, "--episode-set", "val_seen_r2r",
                                "--max-episodes", 2, "--quiet", "--out", RUN, "--resume",
                                *(["--mode", "teleport"] if "--mode" not in a else []), *a))(args),
        Named(r"run\.json: %s: the run was started with" % field,
              unchanged=["{t}/run/episodes.jsonl"]),
        setup=lambda t: base_run(t))
row("resume-different-robot", B_SUCCESS,
    lambda t: kinematic(RUN, "--resume", robot=FETCH),
    Named(r"run\.json: robot\w*: the run was started with", unchanged=["{t}/run/episodes.jsonl"]),
    setup=lambda t: base_run(t, kin=True))
row("resume-different-episodes", B_SUCCESS,
    lambda t: teleport(RUN, "--resume", episodes=os.path.join(t, "other.json")),
    Named(r"run\.json: episode", unchanged=["{t}/run/episodes.jsonl"]),
    setup=lambda t: (base_run(t), episodes_file(t, "other.json", n=2)))
row("resume-different-shard", B_SUCCESS,
    lambda t: teleport(RUN, "--resume", "--shard", "1/2", n=4),
    Named(r"run\.json: shard", unchanged=["{t}/run/episodes.jsonl"]),
    setup=lambda t: must_run(teleport(os.path.join(t, "run"), "--shard", "0/2", n=4)))
row("resume-bad-middle-line", B_SUCCESS,
    lambda t: teleport(RUN, "--resume", n=4),
    Named(r"run/episodes\.jsonl: line 2: not an episode record",
          unchanged=["{t}/run/episodes.jsonl"]), setup=bad_middle_setup)
row("resume-cut-last-line", B_SUCCESS,
    lambda t: teleport(RUN, "--resume", n=4), Check(check_resume_cut), setup=cut_setup)
row("resume-blank-lines", B_SUCCESS,
    lambda t: teleport(RUN, "--agent", "random", "--seed", 3, "--resume", n=5),
    Check(check_resume_blank), setup=blank_line_setup)
row("resume-symlinked-episodes", B_SUCCESS,
    lambda t: teleport(RUN, "--resume", n=4),
    Named(r"run/episodes\.jsonl: is a symbolic link", unchanged=["{t}/target.jsonl"]),
    setup=symlink_setup)
row("report-images-symlink", B_SUCCESS,
    lambda t: nb("report", "--quiet", RUN), Check(check_report_link), setup=report_setup)
row("merge-out-existing-run", B_SUCCESS,
    lambda t: nb("merge", "--out", os.path.join(t, "existing"), os.path.join(t, "s0"),
                 os.path.join(t, "s1")),
    Named(r"--out: .*existing.* exists", unchanged=["{t}/existing"]), setup=merge_setup)
row("merge-out-is-an-input", B_SUCCESS,
    lambda t: nb("merge", "--out", os.path.join(t, "s0"), os.path.join(t, "s0"),
                 os.path.join(t, "s1")),
    Named(r"--out", unchanged=["{t}/s0"]), setup=merge_setup)
row("merge-different-settings", B_SUCCESS,
    lambda t: nb("merge", "--out", os.path.join(t, "m"), os.path.join(t, "s0"),
                 os.path.join(t, "existing")),
    Named(r"summary\.json: agent: differs from", absent=["{t}/m/episodes.jsonl"]),
    setup=merge_setup)
row("merge-not-a-run", B_MINE,
    lambda t: nb("merge", "--out", os.path.join(t, "m"), os.path.join(t, "s0"), W1),
    Named(r"house0001", absent=["{t}/m/episodes.jsonl"]), setup=merge_setup)
row("worldgen-out-existing-world", B_SUCCESS,
    lambda t: nb("worldgen", "--seed", 5, "--quiet", "--out", os.path.join(t, "w")),
    Named(r"--out: .*w\b.*(exists|not empty)", unchanged=["{t}/w"]),
    setup=lambda t: world_copy(t))
row("worldgen-from-scene-out-existing", B_SUCCESS,
    lambda t: nb("worldgen", "--from-scene", os.path.join(W1, "house.glb"), "--graph",
                 os.path.join(W1, "connectivity.json"), "--r2r", 2, "--rxr", 0, "--quiet",
                 "--out", os.path.join(t, "w")),
    Named(r"--out: .*w\b.*(exists|not empty)", unchanged=["{t}/w"]),
    setup=lambda t: world_copy(t))
row("sample-out-existing-file", B_MINE,
    lambda t: nb("sample", "--world", W1, "--count", 2, "--style", "r2r", "--seed", 1, "--out",
                 os.path.join(t, "mine.json")),
    Named(r"mine\.json.*exists|exists.*mine\.json", unchanged=["{t}/mine.json"]),
    setup=lambda t: write(os.path.join(t, "mine.json"), "my notes\n"))
row("build-graph-out-existing-file", B_MINE,
    lambda t: nb("build-graph", "--scene", os.path.join(W1, "house.glb"), "--robot", VLNCE,
                 "--quiet", "--out", os.path.join(t, "mine.json")),
    Named(r"mine\.json.*exists|exists.*mine\.json", unchanged=["{t}/mine.json"]),
    setup=lambda t: write(os.path.join(t, "mine.json"), "my notes\n"))
row("map-out-existing-file", B_MINE,
    lambda t: nb("map", "--world", W1, "--out", os.path.join(t, "mine.png")),
    Named(r"mine\.png.*exists|exists.*mine\.png", unchanged=["{t}/mine.png"]),
    setup=lambda t: write(os.path.join(t, "mine.png"), "my picture\n"))

# One bad episode kills the run
for mode in ("badutf8", "longutf8"):
    row("agent-%s-threads2" % mode, B_KILL,
        (lambda m: lambda t: teleport(RUN, "--agent", agent(t, m, "100004_1"), "--threads", 2,
                                      n=4))(mode),
        Failed(RUN, r"garbage|UTF-8|not JSON", errored=1, total=4))
    row("py-agent-%s-threads2" % mode, B_KILL,
        (lambda m: lambda t: py("py_run_eval", agent(t, m, "100004_1"), 2, 4))(mode),
        Check((lambda t, res: (PyRaises("RuntimeError", r"errored|error").check(t, res),
                               check_failed_run(os.path.join(t, "run"), r"garbage|UTF-8|not JSON",
                                                1, 4)))))
row("py-agent-badutf8-allow-errors", B_KILL,
    lambda t: py("py_run_eval", agent(t, "badutf8", "100004_1"), 2, 4) + ["allow_errors"],
    Check(lambda t, res: (py_result(res).get("raised") and
                          (_ for _ in ()).throw(Fail("raised with allow_errors=True: %s"
                                                     % py_result(res)["message"][:200])),
                          check_failed_run(os.path.join(t, "run"), r"garbage|UTF-8", 1, 4))))
row("agent-garbage-threads2", B_KILL,
    lambda t: teleport(RUN, "--agent", agent(t, "garbage", "100004_1"), "--threads", 2, n=4),
    Failed(RUN, r"garbage", errored=1, total=4))
row("argv-utf8-out", B_KILL,
    lambda t: teleport(os.fsencode(os.path.join(t, "run")) + b"\xff"),
    Named(r"command line: argument \d+: invalid UTF-8"))
row("argv-utf8-world", B_KILL,
    lambda t: nb("eval", "--world", os.fsencode(os.path.join(t, "w")) + b"\xff", "--episode-set",
                 "val_seen_r2r", "--mode", "teleport", "--quiet", "--out", RUN),
    Named(r"invalid UTF-8"), setup=utf8_dir_setup)
row("argv-utf8-agent", B_KILL,
    lambda t: teleport(RUN, "--agent", b"cmd:python3 \xff.py"),
    Named(r"command line: argument \d+: invalid UTF-8"))
row("argv-utf8-score", B_KILL,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(WORLDS, "demo_scoring", "episodes.json"),
                 "--predictions", b"/tmp/pred\xff.json"),
    Named(r"invalid UTF-8"))
row("world-name-utf8", B_KILL,
    lambda t: nb("eval", "--world", os.path.join(t, "w"), "--episode-set", "val_seen_r2r",
                 "--mode", "teleport", "--max-episodes", 1, "--quiet", "--out", RUN),
    Named(r"w/world\.yaml", r"name", r"UTF-8"), setup=utf8_world_setup)
row("world-name-utf8-kinematic", B_KILL,
    lambda t: kinematic(RUN, world=os.path.join(t, "w")),
    Named(r"w/world\.yaml", r"name", r"UTF-8"), setup=utf8_world_setup)
row("py-world-name-utf8", B_KILL,
    lambda t: py("py_worlds", os.path.join(t, "w")),
    PyRaises("ValueError", r"world\.yaml", r"UTF-8"), setup=utf8_world_setup)
row("robot-name-utf8", B_KILL,
    lambda t: kinematic(RUN, robot=os.path.join(t, "robot.yaml")),
    Named(r"robot\.yaml", r"name", r"UTF-8"), setup=utf8_robot_setup)
row("robot-name-utf8-build-graph", B_KILL,
    lambda t: nb("build-graph", "--scene", os.path.join(W1, "house.glb"), "--robot",
                 os.path.join(t, "robot.yaml"), "--quiet", "--out", os.path.join(t, "g.json")),
    Named(r"robot\.yaml", r"name", r"UTF-8"), setup=utf8_robot_setup)
row("py-robot-name-utf8", B_KILL,
    lambda t: py("py_load_robot", os.path.join(t, "robot.yaml")),
    PyRaises("ValueError", r"robot\.yaml", r"UTF-8"), setup=utf8_robot_setup)
row("episode-path-utf8", B_KILL,
    lambda t: teleport(RUN, episodes=os.path.join(t, "eps.json")),
    Named(r"eps\.json", r"UTF-8"), setup=utf8_episodes_setup)
row("episode-instruction-latin1", B_KILL,
    lambda t: teleport(RUN, episodes=os.path.join(t, "eps.json")),
    Named(r"eps\.json", r"UTF-8"), setup=utf8_instruction_setup)
row("py-episode-path-utf8", B_KILL,
    lambda t: py("py_load_episodes", os.path.join(t, "eps.json")),
    PyRaises("ValueError", r"eps\.json", r"UTF-8"), setup=utf8_episodes_setup)
row("py-score-empty-reference", B_KILL, lambda t: py("py_score_empty", "reference"),
    PyRaises("ValueError", r"score: reference: is empty"))
row("py-score-empty-path", B_KILL, lambda t: py("py_score_empty", "path"),
    PyRaises("ValueError", r"score: path: is empty"))

# Option ranges and size limits
HOUSE_GLB = os.path.join(W1, "house.glb")


def build_graph(*extra, robot=VLNCE):
    return lambda t: nb("build-graph", "--scene", HOUSE_GLB, "--robot", robot, "--quiet", "--out",
                        os.path.join(t, "g.json"), *extra)


def graph_fit(*extra, robot=VLNCE):
    return lambda t: nb("graph-fit", "--world", W1, "--robot", robot, *extra)


def map_cmd(*extra):
    return lambda t: nb("map", "--world", W1, "--out", os.path.join(t, "m.png"), *extra)


row("build-graph-threads-100000", B_RANGE, build_graph("--threads", 100000),
    Named(r"build-graph: --threads: expected 0 \(all cores\) to \d+, got 100000", absent=["{t}/g.json"]))
row("graph-fit-threads-1000", B_RANGE, graph_fit("--threads", 1000),
    Named(r"graph-fit: --threads: expected .*got 1000"))
row("graph-fit-grid-1e-9-step", B_RANGE, graph_fit("--grid-lambda-d", "0:1e9:1e-9"),
    Named(r"--grid-lambda-d"))
row("graph-fit-grid-lambda-p-nan", B_MINE, graph_fit("--grid-lambda-p", "nan"),
    Named(r"--grid-lambda-p"))
row("graph-fit-grid-lambda-p-inf-range", B_MINE, graph_fit("--grid-lambda-p", "0:inf:1"),
    Named(r"--grid-lambda-p"))
row("graph-fit-cell-0.001", B_MINE, graph_fit("--cell", "0.001"), Named(r"graph-fit: --cell"))
row("build-graph-spacing-0.01", B_RANGE, build_graph("--spacing", "0.01"),
    Named(r"build-graph: --spacing: expected metres in .*got 0\.01"))
row("build-graph-cell-0.001", B_RANGE, build_graph("--cell", "0.001"),
    Named(r"build-graph: --cell: expected .*got 0\.001"))
row("build-graph-spacing-nan", B_MINE, build_graph("--spacing", "nan"), Named(r"--spacing"))
row("build-graph-lambda-d-inf", B_MINE, build_graph("--lambda-d", "inf"), Named(r"--lambda-d"))
row("build-graph-node-clearance-1e308", B_MINE, build_graph("--node-clearance", "1e308"),
    Named(r"--node-clearance"))
row("build-graph-body-margin-neg", B_MINE, build_graph("--body-margin", "-1"), Named(r"--body-margin"))
row("build-graph-seed-neg", B_RANGE, build_graph("--seed", "-1"), Named(r"--seed: expected an integer"))
row("build-graph-scene-empty-file", B_MINE,
    lambda t: nb("build-graph", "--scene", write(os.path.join(t, "empty.glb"), b""), "--robot",
                 VLNCE, "--quiet", "--out", os.path.join(t, "g.json")),
    Named(r"empty\.glb"))
row("build-graph-scene-directory", B_MINE,
    lambda t: nb("build-graph", "--scene", W1, "--robot", VLNCE, "--quiet", "--out",
                 os.path.join(t, "g.json")),
    Named(r"house0001"))
row("map-px-per-m-neg5", B_RANGE, map_cmd("--px-per-m", "-5"),
    Named(r"map: --px-per-m: expected pixels per metre in .*got -5"))
row("map-px-per-m-nan", B_RANGE, map_cmd("--px-per-m", "nan"), Named(r"map: --px-per-m"))
row("map-px-per-m-1e6", B_MINE, map_cmd("--px-per-m", "1e6"), Named(r"map: --px-per-m"))
row("map-floor-99", B_MINE, map_cmd("--floor", "99"), Named(r"--floor.*99|99.*--floor"))
row("map-episode-unknown", B_MINE,
    lambda t: nb("map", "--world", W1, "--out", os.path.join(t, "m.png"), "--run", RUN,
                 "--episode", "nope_0"),
    Named(r"nope_0"), setup=lambda t: base_run(t))
row("resume-not-a-run-file", B_RANGE, lambda t: teleport(RUN, "--resume"),
    Named(r"run/(episodes\.jsonl|run\.json)", unchanged=["{t}/run/episodes.jsonl"]),
    setup=not_run_setup)
row("resume-not-a-run-file-with-runjson", B_RANGE, lambda t: teleport(RUN, "--resume"),
    Named(r"run/episodes\.jsonl: line 1: not an episode record",
          unchanged=["{t}/run/episodes.jsonl"]), setup=not_run_with_runjson_setup)
row("map-run-not-a-run-file", B_MINE,
    lambda t: nb("map", "--world", W1, "--out", os.path.join(t, "m.png"), "--run", RUN,
                 "--episode", "1_0"),
    Named(r"episodes\.jsonl"), setup=not_run_setup)
row("report-not-a-run-file", B_MINE, lambda t: nb("report", "--quiet", RUN),
    Named(r"run"), setup=not_run_setup)
row("gzip-whitespace-eval", B_RANGE,
    lambda t: teleport(RUN, episodes=os.path.join(t, "ws.json.gz")),
    Named(r"ws\.json\.gz"), setup=gzip_setup)
row("gzip-whitespace-score", B_RANGE,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(t, "ws.json.gz"), "--predictions",
                 os.path.join(WORLDS, "demo_scoring", "predictions.json")),
    Named(r"ws\.json\.gz"), setup=gzip_setup)
row("gzip-truncated", B_MINE,
    lambda t: teleport(RUN, episodes=write(os.path.join(t, "cut.json.gz"),
                                           zlib.compress(open(W1_SET, "rb").read())[:100])),
    Named(r"cut\.json\.gz"))
row("episodes-empty-file", B_MINE, lambda t: teleport(RUN, episodes=write(os.path.join(t, "e.json"), "")),
    Named(r"e\.json", absent=[RUN]))
row("episodes-empty-array", B_MINE, lambda t: teleport(RUN, episodes=write(os.path.join(t, "e.json"), "[]")),
    Named(r"e\.json|no episodes", absent=[RUN]))
row("episodes-blank-lines-jsonl", B_MINE,
    lambda t: teleport(RUN, episodes=write(os.path.join(t, "e.jsonl"), "\n\n  \n")),
    Named(r"e\.jsonl|no episodes", absent=[RUN]))
row("episodes-directory", B_MINE, lambda t: teleport(RUN, episodes=W1),
    Named(r"house0001", r"[Dd]irectory|not a (regular )?file", absent=[RUN]))
row("episodes-missing-file", B_MINE, lambda t: teleport(RUN, episodes=os.path.join(t, "none.json")),
    Named(r"none\.json", absent=[RUN]))
row("episode-set-unknown", B_MINE,
    lambda t: nb("eval", "--world", W1, "--episode-set", "nope", "--mode", "teleport", "--out", RUN),
    Named(r"nope", absent=[RUN]))
row("connectivity-empty-file", B_MINE,
    lambda t: nb("eval", "--world", os.path.join(t, "w"), "--episode-set", "val_seen_r2r",
                 "--mode", "teleport", "--quiet", "--out", RUN),
    Named(r"w/connectivity\.json"), setup=connectivity_empty_setup)

# Physical ranges and the protocol
for field in ("radius_m", "height_m"):
    row("robot-%s-1e9-eval" % field, B_PHYS,
        (lambda f: lambda t: kinematic(RUN, robot=robot_file(t, **{f: "1e9"})))(field),
        Named(r"robot\.yaml", field, absent=[RUN]))
    row("robot-%s-1e9-build-graph" % field, B_PHYS,
        (lambda f: lambda t: build_graph(robot=robot_file(t, **{f: "1e9"}))(t))(field),
        Named(r"robot\.yaml", field))
    row("py-robot-%s-1e9" % field, B_PHYS,
        (lambda f: lambda t: py("py_load_robot", robot_file(t, **{f: "1e9"})))(field),
        PyRaises("ValueError", r"robot\.yaml", field))
row("robot-radius-1e9-validate", B_PHYS,
    lambda t: nb("validate", "--world", W1, "--robot", robot_file(t, radius_m="1e9"), "--quiet",
                 "--threads", 1, "--out", RUN),
    Named(r"robot\.yaml", r"radius_m"))
row("robot-radius-1e9-mattersim", B_PHYS, lambda t: py("py_mattersim", "embody_bad_robot"),
    PyRaises("ValueError", r"robot\.yaml", r"radius_m"))
row("robot-mass-neg", B_MINE, lambda t: kinematic(RUN, robot=robot_file(t, mass_kg="-20")),
    Named(r"robot\.yaml", r"mass_kg"))
row("robot-velocity-inf", B_MINE,
    lambda t: kinematic(RUN, robot=robot_file(t, max_linear_velocity_m_per_s=".inf")),
    Named(r"robot\.yaml", r"max_linear_velocity"))
row("robot-camera-above-height", B_MINE,
    lambda t: kinematic(RUN, robot=robot_file(t, camera_height_m="1e6")),
    Named(r"robot\.yaml", r"camera_height_m"))
row("robot-empty-file", B_MINE, lambda t: kinematic(RUN, robot=write(os.path.join(t, "r.yaml"), "")),
    Named(r"r\.yaml"))
row("robot-directory", B_MINE, lambda t: kinematic(RUN, robot=ROBOTS),
    Named(r"robots", r"[Dd]irectory|not a (regular )?file"))
row("noise-sigma-1e308", B_PHYS,
    lambda t: kinematic(RUN, "--noise", write(os.path.join(t, "noise.yaml"), open(NOISE).read().replace(
        "along_m: {mean: 0.014, sigma: 0.077}", "along_m: {mean: 0.014, sigma: 1e308}"))),
    Named(r"noise\.yaml", r"along_m|sigma", absent=[RUN]))
row("noise-localisation-1e308", B_PHYS,
    lambda t: kinematic(RUN, "--noise", write(os.path.join(t, "noise.yaml"), open(NOISE).read().replace(
        "position_sigma_m: 0.2", "position_sigma_m: 1e308"))),
    Named(r"noise\.yaml", r"position_sigma_m", absent=[RUN]))
row("noise-drift-neg-inf", B_PHYS,
    lambda t: kinematic(RUN, "--noise", write(os.path.join(t, "noise.yaml"), open(NOISE).read().replace(
        "deg_per_m: 4.6", "deg_per_m: -.inf"))),
    Named(r"noise\.yaml", r"deg_per_m", absent=[RUN]))
row("robustness-sweep-1e308", B_PHYS,
    lambda t: nb("robustness", "--world", W1, "--episode-set", "val_seen_r2r", "--mode",
                 "kinematic", "--robot", VLNCE, "--max-episodes", 1, "--seeds", 1, "--sweep",
                 "actuation=0,1e308", "--quiet", "--out", RUN),
    Named(r"--sweep", r"1e\+?308"))
row("robustness-sweep-neg", B_MINE,
    lambda t: nb("robustness", "--world", W1, "--episode-set", "val_seen_r2r", "--mode",
                 "kinematic", "--robot", VLNCE, "--max-episodes", 1, "--seeds", 1, "--sweep",
                 "slip=-1,nan", "--quiet", "--out", RUN),
    Named(r"--sweep"))
row("robustness-seeds-0", B_MINE,
    lambda t: nb("robustness", "--world", W1, "--episode-set", "val_seen_r2r", "--mode",
                 "kinematic", "--robot", VLNCE, "--max-episodes", 1, "--seeds", 0, "--sweep",
                 "slip=0,1", "--quiet", "--out", RUN),
    Named(r"--seeds"))
for v in ("0", "-1", "100000000"):
    row("max-actions-%s" % v, B_PHYS, (lambda v: lambda t: teleport(RUN, "--max-actions", v))(v),
        Named(r"--max-actions: must be 1 to \d+ actions per episode, got %s" % v, absent=[RUN]))
row("py-run-eval-max-actions-0", B_PHYS, lambda t: py("py_run_eval_opt", "max_actions", "0"),
    PyRaises("ValueError", r"max.actions"))
row("py-session-max-actions-neg", B_PHYS, lambda t: py("py_session", -1),
    PyRaises("ValueError", r"max.actions"))
row("mattersim-embodiment-max-actions-0", B_PHYS, lambda t: py("py_mattersim", "embody_max_actions"),
    PyRaises("ValueError", r"max.actions"))
row("seed-neg-eval", B_PHYS, lambda t: teleport(RUN, "--seed", "-1"),
    Named(r"--seed: expected an integer", absent=[RUN]))
row("py-run-eval-seed-neg", B_PHYS, lambda t: py("py_run_eval_opt", "seed", "-1"),
    PyRaises("ValueError|TypeError", r"seed|incompatible"))
row("worldgen-seed-huge", B_MINE,
    lambda t: nb("worldgen", "--seed", "99999999999", "--quiet", "--out", os.path.join(t, "w")),
    Named(r"--seed", absent=["{t}/w"]))
row("worldgen-rooms-out-of-range", B_MINE,
    lambda t: nb("worldgen", "--seed", 1, "--rooms", "20-30", "--quiet", "--out", os.path.join(t, "w")),
    Named(r"--rooms", absent=["{t}/w"]))
row("worldgen-r2r-neg", B_MINE,
    lambda t: nb("worldgen", "--seed", 1, "--r2r", "-5", "--quiet", "--out", os.path.join(t, "w")),
    Named(r"--r2r", absent=["{t}/w"]))
row("sample-count-0", B_MINE,
    lambda t: nb("sample", "--world", W1, "--count", 0, "--style", "r2r", "--seed", 1, "--out",
                 os.path.join(t, "s.json")),
    Named(r"--count", absent=["{t}/s.json"]))
row("sample-first-id-neg", B_MINE,
    lambda t: nb("sample", "--world", W1, "--count", 2, "--style", "r2r", "--seed", 1,
                 "--first-id", "-5", "--out", os.path.join(t, "s.json")),
    Named(r"--first-id", absent=["{t}/s.json"]))
for v in ("1.5", "99999999999999", "0", "-3"):
    row("planner-max-iterations-%s" % v, B_PHYS,
        (lambda v: lambda t: kinematic(RUN, "--planner", planner_file(t, max_iterations=v)))(v),
        Named(r"planner\.yaml", r"max_iterations", absent=[RUN]))
row("planner-max-iterations-1.5-validate", B_PHYS,
    lambda t: nb("validate", "--world", W1, "--robot", VLNCE, "--planner",
                 planner_file(t, max_iterations="1.5"), "--quiet", "--threads", 1, "--out", RUN),
    Named(r"planner\.yaml", r"max_iterations"))
row("planner-resolution-0", B_MINE,
    lambda t: kinematic(RUN, "--planner", planner_file(t, resolution_m="0")),
    Named(r"planner\.yaml", r"resolution_m"))
row("planner-bounds-1e308", B_MINE,
    lambda t: kinematic(RUN, "--planner", planner_file(t, bounds_margin_m="1e308")),
    Named(r"planner\.yaml", r"bounds_margin_m"))
row("connectivity-pose-1e308-teleport", B_PHYS,
    lambda t: nb("eval", "--world", os.path.join(t, "w"), "--episode-set", "val_seen_r2r",
                 "--mode", "teleport", "--max-episodes", 1, "--quiet", "--out", RUN),
    Named(r"w/connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e308-kinematic", B_PHYS,
    lambda t: kinematic(RUN, world=os.path.join(t, "w")),
    Named(r"w/connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e308-validate", B_PHYS,
    lambda t: nb("validate", "--world", os.path.join(t, "w"), "--robot", VLNCE, "--quiet",
                 "--threads", 1, "--out", RUN),
    Named(r"w/connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e308-graph-stats", B_PHYS,
    lambda t: nb("graph-stats", "--world", os.path.join(t, "w")),
    Named(r"connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e308-worldgen-from-scene", B_PHYS,
    lambda t: nb("worldgen", "--from-scene", HOUSE_GLB, "--graph",
                 os.path.join(t, "w", "connectivity.json"), "--r2r", 2, "--rxr", 0, "--quiet",
                 "--out", os.path.join(t, "out")),
    Named(r"connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e308-py", B_PHYS, lambda t: py("py_worlds", os.path.join(t, "w")),
    PyRaises("ValueError", r"connectivity\.json", r"pose"), setup=pose_setup)
row("connectivity-pose-1e400", B_MINE,
    lambda t: nb("eval", "--world", os.path.join(t, "w"), "--episode-set", "val_seen_r2r",
                 "--mode", "teleport", "--max-episodes", 1, "--quiet", "--out", RUN),
    Named(r"w/connectivity\.json"), setup=pose_nan_setup)
row("r2r-without-heading", B_PHYS,
    lambda t: teleport(RUN, episodes=episodes_file(t, "eps.json", lambda r: r[1].pop("heading"))),
    Named(r"eps\.json", r"\[1\]", r"heading", absent=[RUN]))
row("py-r2r-without-heading", B_PHYS,
    lambda t: py("py_load_episodes", episodes_file(t, "eps.json", lambda r: r[1].pop("heading"))),
    PyRaises("ValueError", r"eps\.json", r"heading"))
row("r2r-heading-nan", B_MINE,
    lambda t: teleport(RUN, episodes=write(os.path.join(t, "eps.json"), json.dumps(
        load_json(W1_SET)[:1]).replace('"heading": 1.751', '"heading": 1e999'))),
    Named(r"eps\.json", absent=[RUN]))
row("r2r-non-adjacent-hop", B_PHYS,
    lambda t: teleport(RUN, episodes=episodes_file(t, "eps.json", hop)),
    Named(r"eps\.json", r"path", r"adjacent|not an edge|no edge|neighbour", absent=[RUN]))
row("r2r-non-adjacent-hop-kinematic", B_PHYS,
    lambda t: kinematic(RUN, episodes=episodes_file(t, "eps.json", hop)),
    Named(r"eps\.json", r"path", r"adjacent|not an edge|no edge|neighbour", absent=[RUN]))
row("r2r-unknown-viewpoint", B_MINE,
    lambda t: teleport(RUN, episodes=episodes_file(t, "eps.json",
                                                   lambda r: r[0]["path"].__setitem__(1, "nope"))),
    Named(r"eps\.json", r"nope", absent=[RUN]))
row("r2r-unknown-scan", B_MINE,
    lambda t: teleport(RUN, episodes=episodes_file(t, "eps.json",
                                                   lambda r: r[0].__setitem__("scan", "nope"))),
    Named(r"eps\.json", r"nope", absent=[RUN]))
row("agent-extra-lines", B_PHYS,
    lambda t: teleport(RUN, "--agent", agent(t, "extra", "100004_1"), "--threads", 1, n=3),
    Failed(RUN, r"protocol out of sync", errored=1, total=3))
row("agent-extra-lines-threads2", B_PHYS,
    lambda t: teleport(RUN, "--agent", agent(t, "extra", "100004_1"), "--threads", 2, n=4),
    Failed(RUN, r"protocol out of sync", errored=1, total=4))
row("agent-wrong-step", B_PHYS,
    lambda t: teleport(RUN, "--agent", agent(t, "wrongstep", "100004_1"), "--threads", 1, n=3),
    Failed(RUN, r"protocol out of sync", errored=1, total=3))
row("agent-forked-child", B_PHYS,
    lambda t: teleport(RUN, "--agent", agent(t, "fork", os.path.join(t, "pids")), "--threads", 2,
                       n=2),
    Check(check_fork), setup=fork_setup)

# More found the same way
for v in ("-1", "100000", "nan"):
    row("eval-threads-%s" % v, B_MINE, (lambda v: lambda t: teleport(RUN, "--threads", v))(v),
        Named(r"--threads", absent=[RUN]))
row("validate-threads-100000", B_MINE,
    lambda t: nb("validate", "--world", W1, "--robot", VLNCE, "--quiet", "--threads", 100000,
                 "--out", RUN),
    Named(r"--threads", absent=[RUN]))
for v in ("3/2", "0/0", "1/-2", "-1/2", "a/b", "0/100000000"):
    row("shard-%s" % v.replace("/", "of"), B_MINE,
        (lambda v: lambda t: teleport(RUN, "--shard", v))(v),
        Named(r"--shard", absent=[RUN]))
row("max-episodes-neg", B_MINE,
    lambda t: nb("eval", "--world", W1, "--episode-set", "val_seen_r2r", "--mode", "teleport",
       "--max-episodes", "-5", "--quiet", "--out", RUN),
    Named(r"--max-episodes", absent=[RUN]))
for v in ("1.5", "nan", "-0.1"):
    row("agent-noisy-%s" % v, B_MINE, (lambda v: lambda t: teleport(RUN, "--agent", "noisy:" + v))(v),
        Named(r"--agent|noisy", absent=[RUN]))
row("agent-walker-neg", B_MINE, lambda t: teleport(RUN, "--agent", "walker:-1"),
    Named(r"--agent|walker", absent=[RUN]))
for v in ("-5", "nan", "1e308", "0"):
    row("agent-cmd-timeout-%s" % v, B_MINE,
        (lambda v: lambda t: teleport(RUN, "--agent", "cmd@%s:python3 x.py" % v))(v),
        Named(r"--agent|cmd@", absent=[RUN]))
row("agent-cmd-empty", B_MINE, lambda t: teleport(RUN, "--agent", "cmd:"),
    Named(r"--agent|cmd", absent=[RUN]))
row("agent-cmd-missing-program", B_MINE,
    lambda t: teleport(RUN, "--agent", "cmd:/nonexistent/agent", "--threads", 1, n=2),
    Failed(RUN, r"cannot start|No such file", errored=2, total=2))
row("agent-replay-missing", B_MINE, lambda t: teleport(RUN, "--agent", "replay:" + os.path.join(T, "none.json")),
    Named(r"none\.json", absent=[RUN]))
row("agent-marval-not-a-checkpoint", B_MINE,
    lambda t: teleport(RUN, "--agent", "marval:" + write(os.path.join(t, "x.pt"), "not a model")),
    Named(r"x\.pt"))
row("score-success-distance-inf", B_MINE,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(WORLDS, "demo_scoring", "episodes.json"),
                 "--predictions", os.path.join(WORLDS, "demo_scoring", "predictions.json"),
                 "--success-distance", "inf"),
    Named(r"--success-distance"))
row("score-success-distance-nan", B_MINE,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(WORLDS, "demo_scoring", "episodes.json"),
                 "--predictions", os.path.join(WORLDS, "demo_scoring", "predictions.json"),
                 "--success-distance", "nan"),
    Named(r"--success-distance"))
row("score-predictions-empty-file", B_MINE,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(WORLDS, "demo_scoring", "episodes.json"),
                 "--predictions", write(os.path.join(t, "p.json"), "")),
    Named(r"p\.json"))
row("score-trajectory-heading-nan", B_MINE,
    lambda t: nb("score", "--connectivity", os.path.join(WORLDS, "demo_scoring", "connectivity"),
                 "--episodes", os.path.join(WORLDS, "demo_scoring", "episodes.json"),
                 "--predictions", write(os.path.join(t, "p.json"), re.sub(
                     r"\[\s*(\"[0-9a-f]+\")\s*,\s*[-0-9.e]+", r"[\1, 1e999",
                     open(os.path.join(WORLDS, "demo_scoring", "predictions.json")).read(), 1))),
    Named(r"p\.json"))
row("report-worst-neg", B_MINE, lambda t: nb("report", "--quiet", "--worst", "-1", RUN),
    Named(r"--worst"), setup=lambda t: base_run(t))
row("report-max-rows-neg", B_MINE, lambda t: nb("report", "--quiet", "--max-rows", "-1", RUN),
    Named(r"--max-rows"), setup=lambda t: base_run(t))
row("render-views-0", B_MINE,
    lambda t: nb("render", "--world", W1, "--viewpoint", load_json(W1_SET)[0]["path"][0],
                 "--views", 0, "--out", os.path.join(t, "r")),
    Named(r"--views"))
row("render-pose-1e308", B_MINE,
    lambda t: nb("render", "--world", W1, "--pose", "1e308,0,0,0", "--views", 1, "--out",
                 os.path.join(t, "r")),
    Named(r"--pose"))
row("render-elevation-nan", B_MINE,
    lambda t: nb("render", "--world", W1, "--viewpoint", load_json(W1_SET)[0]["path"][0],
                 "--views", 1, "--elevation", "nan", "--out", os.path.join(t, "r")),
    Named(r"--elevation"))
row("mattersim-batch-0", B_MINE, lambda t: py("py_mattersim", "batch0"),
    PyRaises("ValueError|RuntimeError", r"[Bb]atch"))
row("mattersim-heading-inf", B_MINE, lambda t: py("py_mattersim", "heading_inf"),
    PyRaises("ValueError", r"finite|heading"))


# --- the runner -----------------------------------------------------------------------------

def run_row(r, base):
    t = os.path.join(base, re.sub(r"[^A-Za-z0-9_.-]", "_", r["id"]))
    os.makedirs(t)
    try:
        if r["setup"]:
            r["setup"](t)
        r["expect"].before(t)
    except Fail as e:
        return "set-up: %s" % e
    if r["cmd"] is None:
        res = Result([], 0, "", "", 0.0, False)
    else:
        argv = [a.replace("{t}", t) if isinstance(a, str) else a for a in r["cmd"](t)]
        res = run(argv)
        why = crash_of(res)
        if why:
            return "%s: %s" % (why, res.excerpt(300))
        if os.environ.get("NAVBRIDGE_VERBOSE"):
            print("     exit %s: %s" % (res.rc, res.excerpt(300)))
    try:
        r["expect"].check(t, res)
    except Fail as e:
        return str(e)
    except (OSError, ValueError, KeyError, TypeError) as e:
        return "check raised %s: %s" % (type(e).__name__, e)
    return None


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--py":
        name, t, args = sys.argv[2], sys.argv[3], sys.argv[4:]
        kw = {}
        if args and args[-1] == "allow_errors":
            args, kw = args[:-1], {"allow_errors": True}
        PY[name](t, *args, **kw)
        return
    if not os.path.exists(NB):
        sys.exit("no %s: build navbridge first" % NB)
    only = re.compile(sys.argv[1]) if len(sys.argv) > 1 else None
    ids = [r["id"] for r in ROWS]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        sys.exit("duplicate row ids: %s" % sorted(dup))
    base = tempfile.mkdtemp(prefix="navbridge_bad_inputs_")
    failed, ran = [], 0
    t0 = time.time()
    try:
        for r in ROWS:
            if only and not only.search(r["id"]):
                continue
            ran += 1
            t1 = time.time()
            why = run_row(r, base)
            dt = time.time() - t1
            if why:
                failed.append(r["id"])
                print("FAIL %s: %s  [%s; %.1f s]" % (r["id"], why, r["bullet"], dt), flush=True)
            else:
                print("ok   %s  [%.1f s]" % (r["id"], dt), flush=True)
    finally:
        if not os.environ.get("NAVBRIDGE_KEEP_TMP"):
            shutil.rmtree(base, ignore_errors=True)
        else:
            print("kept", base)
    print("%d of %d rows ok, %d failed (%.0f s)" % (ran - len(failed), ran, len(failed),
                                                    time.time() - t0))
    if failed:
        sys.exit("failed rows: " + " ".join(failed))


if __name__ == "__main__":
    main()

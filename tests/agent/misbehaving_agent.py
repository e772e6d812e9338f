#!/usr/bin/env python3
"""A test agent for tests/agent/external_agent_test.cpp: plays the oracle (like
docs/examples/oracle_agent.py) except in the episodes named on the command line, where it
misbehaves at its first step as MODE says:

    misbehaving_agent.py MODE EPISODE_ID...
        MODE: crash | hang | garbage | badindex | badutf8 | longutf8 | extra | wrongstep | ok
    misbehaving_agent.py fork PIDFILE    plays the oracle, after forking a helper that sleeps
                                         for an hour; appends the helper's pid to PIDFILE
    misbehaving_agent.py log FILE [V] [features]
                                         plays the oracle speaking protocol V (default 2) and
                                         appends every step message to FILE, one JSON per line;
                                         with `features` (V >= 3) its hello asks for features
"""
import json
import os
import subprocess
import sys
import time

mode = sys.argv[1]
bad = set(sys.argv[2:])
log = None
protocol = 1
if mode == "log":
    log = open(sys.argv[2], "a")
    protocol = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    wants_features = len(sys.argv) > 4 and sys.argv[4] == "features"
    bad = set()
if mode == "fork":
    helper = subprocess.Popen(["sleep", "3600"], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL)
    with open(sys.argv[2], "a") as f:
        f.write("%d\n" % helper.pid)
reference = []
episode = ""
for line in sys.stdin:
    msg = json.loads(line)
    if msg["type"] == "hello":
        out = {"type": "hello", "protocol": protocol, "name": "misbehaving", "reference": True}
        if log and wants_features:
            out["features"] = True
    elif msg["type"] == "reset":
        reference = msg.get("reference", [])
        episode = msg["episode"]
        continue
    elif msg["type"] == "step":
        if log:
            log.write(json.dumps(msg) + "\n")
            log.flush()
        if episode in bad:
            if mode == "crash":
                sys.exit(3)
            if mode == "hang":
                time.sleep(3600)
            if mode == "garbage":
                sys.stdout.write("this is not json\n")
                sys.stdout.flush()
                continue
            if mode == "badindex":
                sys.stdout.write(json.dumps({"action": 999}) + "\n")
                sys.stdout.flush()
                continue
            if mode == "badutf8":
                sys.stdout.buffer.write(b"\xff\xfe not utf-8\n")
                sys.stdout.flush()
                continue
            if mode == "longutf8":
                # Valid UTF-8 but not JSON; byte 200 falls inside a two-byte character.
                sys.stdout.write("x" + "\u00e9" * 150 + "\n")
                sys.stdout.flush()
                continue
        here = msg["viewpoint"]
        ids = [c["viewpoint"] for c in msg["candidates"]]
        action = "stop"
        if here in reference and here != reference[-1]:
            k = len(reference) - 1 - reference[::-1].index(here)
            if reference[k + 1] in ids:
                action = ids.index(reference[k + 1])
        out = {"action": action}
        if episode in bad and mode == "extra":
            # One reply too many, in the same write: the second would be taken as the answer to
            # the next step.
            sys.stdout.write(json.dumps(out) + "\n" + json.dumps(out) + "\n")
            sys.stdout.flush()
            continue
        if episode in bad and mode == "wrongstep":
            out["step"] = msg["step"] + 7
    else:
        continue
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()

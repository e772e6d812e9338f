#!/usr/bin/env python3
"""A test agent for tests/agent/external_agent_test.cpp: plays the oracle (like
docs/examples/oracle_agent.py) except in the episodes named on the command line, where it
misbehaves at its first step as MODE says:

    misbehaving_agent.py MODE EPISODE_ID...     MODE: crash | hang | garbage | badindex | ok
"""
import json
import sys
import time

mode = sys.argv[1]
bad = set(sys.argv[2:])
reference = []
episode = ""
for line in sys.stdin:
    msg = json.loads(line)
    if msg["type"] == "hello":
        out = {"type": "hello", "protocol": 1, "name": "misbehaving", "reference": True}
    elif msg["type"] == "reset":
        reference = msg.get("reference", [])
        episode = msg["episode"]
        continue
    elif msg["type"] == "step":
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
        here = msg["viewpoint"]
        ids = [c["viewpoint"] for c in msg["candidates"]]
        action = "stop"
        if here in reference and here != reference[-1]:
            k = len(reference) - 1 - reference[::-1].index(here)
            if reference[k + 1] in ids:
                action = ids.index(reference[k + 1])
        out = {"action": action}
    else:
        continue
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()

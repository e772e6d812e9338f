#!/usr/bin/env python3
"""An external navbridge agent (docs/agent-protocol.md, version 3) that runs a MARVAL checkpoint
on the features navbridge sends it, and on nothing else.

Its hello asks for features; every step message then carries the 36 views' features and each
candidate's (base64 of little-endian float32), which navbridge.MarvalPolicy turns back into
what the built-in `marval:` agent reads. Run with the observations the checkpoint was trained
on and its candidate origin (what `--agent marval:` implies is not implied for a cmd: agent:
pass them), it takes the same actions as `--agent marval:CHECKPOINT`
(tests/python/test_feature_agents_e2e.py checks this):

    PYTHONPATH=build/python build/bin/navbridge eval --world worlds/house0003 \
      --episode-set val_seen_r2r --mode teleport --observations rendered --features semantic \
      --render-config configs/render/marval_tiny.yaml --candidates body-camera \
      --agent "cmd:python3 docs/examples/marval_agent.py agent/models/marval_tiny.pt" --out runs/x

navbridge.MarvalPolicy(CHECKPOINT).views says how the checkpoint's views were rendered and where
its candidates were measured from. With --observations lookup and a feature file of the same
extractor and size (navbridge features) it runs on looked-up features instead.
"""
import json
import sys

import navbridge


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: marval_agent.py CHECKPOINT")
    policy = navbridge.MarvalPolicy(sys.argv[1])
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg.get("type")
        if kind == "hello":
            reply = {"type": "hello", "protocol": 3, "name": "marval-features", "features": True}
        elif kind == "reset":
            policy.reset(msg)
            continue
        elif kind == "step":
            reply = {"action": policy.act(msg), "step": msg["step"]}
        else:
            continue
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()

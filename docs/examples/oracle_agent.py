#!/usr/bin/env python3
"""An external navbridge agent (docs/agent-protocol.md) that plays the oracle.

It asks for the episode's reference path in its hello ("reference": true), then at every step
moves to the next reference node when it is a candidate, and stops at the goal. Off the
reference (only possible in embodied modes) it heads for the candidate closest in index to a
later reference node it can see, or stops.

    navbridge eval --world worlds/house0001 --episode-set val_seen_r2r --mode teleport \
      --agent "cmd:python3 docs/examples/oracle_agent.py" --out runs/external-oracle

Standard library only; one JSON object per line on stdin and stdout.
"""
import json
import sys


def main():
    reference = []
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg.get("type")
        if kind == "hello":
            reply = {"type": "hello", "protocol": 1, "name": "example-oracle", "reference": True}
        elif kind == "reset":
            reference = msg.get("reference", [])
            continue  # reset has no reply
        elif kind == "step":
            reply = {"action": choose(msg, reference)}
        else:
            continue  # unknown messages are ignored (forward compatibility)
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


def choose(step, reference):
    here = step["viewpoint"]
    if not reference or here == reference[-1]:
        return "stop"
    ids = [c["viewpoint"] for c in step["candidates"]]
    # On the reference: the node after its last visit of `here`.
    if here in reference:
        k = len(reference) - 1 - reference[::-1].index(here)
        nxt = reference[k + 1]
        return ids.index(nxt) if nxt in ids else "stop"
    # Off it: the furthest reference node that is a candidate.
    for node in reversed(reference):
        if node in ids:
            return ids.index(node)
    return "stop"


if __name__ == "__main__":
    main()

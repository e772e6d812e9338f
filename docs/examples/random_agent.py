#!/usr/bin/env python3
"""An external navbridge agent (docs/agent-protocol.md) that walks at random.

At every step it stops with probability 0.1 (or when there is no candidate), otherwise it moves
to a uniformly chosen candidate. Its draws come only from the episode seed in the reset message,
so a run is reproducible.

    navbridge eval --world worlds/house0001 --episode-set val_seen_r2r --mode teleport \
      --agent "cmd:python3 docs/examples/random_agent.py" --out runs/external-random
"""
import json
import random
import sys


def main():
    rng = random.Random(0)
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg.get("type")
        if kind == "hello":
            reply = {"type": "hello", "protocol": 1, "name": "example-random"}
        elif kind == "reset":
            rng = random.Random(msg["seed"])
            continue
        elif kind == "step":
            n = len(msg["candidates"])
            if n == 0 or rng.random() < 0.1:
                reply = {"action": "stop"}
            else:
                reply = {"action": rng.randrange(n)}
        else:
            continue
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()

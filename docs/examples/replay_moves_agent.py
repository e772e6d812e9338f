#!/usr/bin/env python3
"""An external navbridge agent (docs/agent-protocol.md, version 4) that replays the moves of a
run off the graph (action space lowlevel, waypoint or command).

It reads RUN_DIR/episodes.jsonl of an earlier run (e.g. of the built-in oracle-lowlevel or
oracle-waypoint), names that run's action space in its hello, and answers each episode's steps
with the moves recorded for that episode id, in order, then STOP:

    navbridge eval --world worlds/house0001 --episode-set val_seen_r2r --mode physics \
      --robot configs/robots/vlnce.yaml --agent oracle-lowlevel --out runs/oracle
    navbridge eval --world worlds/house0001 --episode-set val_seen_r2r --mode physics \
      --robot configs/robots/vlnce.yaml \
      --agent "cmd:python3 docs/examples/replay_moves_agent.py runs/oracle" --out runs/replay

A run's episodes depend only on the episode and the seed, so with the same settings the replay
takes the same trajectories as the run it replays. `moves()` turns a record's actions into
replies; the Python module's agents answer the same (docs/python.md).

Standard library only; one JSON object per line on stdin and stdout.
"""
import json
import os
import sys


def reply_of(action):
    """The protocol's reply for one recorded action (docs/eval.md, "Action spaces")."""
    move = action["move"]
    if move == "forward":
        return {"action": "forward"}
    if move == "turn-left":
        return {"action": "turn_left"}
    if move == "turn-right":
        return {"action": "turn_right"}
    if move == "waypoint":
        return {"action": "waypoint", "heading_rad": action["move_heading_rad"],
                "distance_m": action["move_distance_m"]}
    if move == "command":
        return {"action": "command", "turn_rad": action["move_heading_rad"],
                "distance_m": action["move_distance_m"]}
    raise ValueError("not a move off the graph: %r" % move)


def moves(run_dir):
    """(action space, {episode id: [reply, ...]}) of the records in RUN_DIR/episodes.jsonl."""
    spaces, replies = set(), {}
    with open(os.path.join(run_dir, "episodes.jsonl"), encoding="utf-8") as f:
        for line in f:
            if not line.strip():
                continue
            rec = json.loads(line)
            spaces.add(rec.get("action_space", "graph"))
            replies[rec["instr_id"]] = [reply_of(a) for a in rec.get("actions", [])]
    if len(spaces) != 1 or "graph" in spaces:
        raise ValueError("%s: expected the records of one action space off the graph, got %s"
                         % (run_dir, sorted(spaces)))
    return spaces.pop(), replies


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: replay_moves_agent.py RUN_DIR")
    space, replies = moves(sys.argv[1])
    plan = []
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg.get("type")
        if kind == "hello":
            reply = {"type": "hello", "protocol": 4, "name": "replay-moves",
                     "action_space": space}
        elif kind == "reset":
            plan = replies.get(msg["episode"], [])
            continue  # reset has no reply
        elif kind == "step":
            k = msg["step"]
            reply = plan[k] if k < len(plan) else {"action": "stop"}
        else:
            continue  # unknown messages are ignored (forward compatibility)
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A test agent for tests/agent/external_agent_test.cpp (protocol version 4): answers the hello
as told, logs every step message, and answers each step with the same reply.

    space_agent.py LOG HELLO REPLY [STEPS]
        LOG    file the step messages are appended to, one JSON per line
        HELLO  JSON merged into the hello reply, e.g. '{"protocol": 4, "action_space": "lowlevel"}'
        REPLY  the JSON line answered to each step, e.g. '{"action": "turn_left"}'
        STEPS  answer REPLY at the first STEPS steps of an episode, then {"action": "stop"}
               (default 3)

cmd: splits its command line on spaces without quoting: HELLO and REPLY must have no spaces.
"""
import json
import sys

log = open(sys.argv[1], "a")
hello = {"type": "hello", "protocol": 4, "name": "space-agent"}
hello.update(json.loads(sys.argv[2]))
reply = sys.argv[3]
steps = int(sys.argv[4]) if len(sys.argv) > 4 else 3
for line in sys.stdin:
    msg = json.loads(line)
    if msg["type"] == "hello":
        out = json.dumps(hello)
    elif msg["type"] == "step":
        log.write(line if line.endswith("\n") else line + "\n")
        log.flush()
        out = reply if msg["step"] < steps else json.dumps({"action": "stop"})
    else:
        continue
    sys.stdout.write(out + "\n")
    sys.stdout.flush()

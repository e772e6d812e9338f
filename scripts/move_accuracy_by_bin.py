#!/usr/bin/env python3
"""On-path move accuracy of an R2R eval run, by instruction style and by whether the turn a move
needs lies in a 30-degree direction bin that the turn words of worldgen 0.1.1 split in two.

A move is counted while the agent is still on the reference path (every earlier move right);
its turn is the edge's heading less the heading the agent arrives with (the start heading for
the first move, the previous edge's heading after it; heading 0 = +y, clockwise positive).
Worldgen 0.1.1 cut its words at 30, 60 and 150 degrees, the centres of the bins 15-45, 45-75 and
135-165 degrees, so those bins held two kinds of move ("split"); docs/marval.md has the figures.
Instruction styles are the R2R instruction index: 0 turn by turn, 1 room to room, 2 landmarks.

    python3 scripts/move_accuracy_by_bin.py --run out/t --world worlds/house0004 \\
        --world worlds/house0005
"""
import argparse
import collections
import json
import math
import os
import sys

SPLIT_BINS_DEG = [(15.0, 45.0), (45.0, 75.0), (135.0, 165.0)]


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"{path}: {e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, help="an eval --out folder (episodes.jsonl)")
    ap.add_argument("--world", action="append", required=True, help="a world folder (repeat)")
    ap.add_argument("--episode-set", default="val_unseen_r2r", help="the run's episode set")
    args = ap.parse_args()

    episodes, positions = {}, {}
    for w in args.world:
        for e in load_json(os.path.join(w, "episodes", args.episode_set + ".json")):
            episodes[(e["scan"], str(e["path_id"]))] = e
        for n in load_json(os.path.join(w, "connectivity.json")):
            positions[n["image_id"]] = (n["pose"][3], n["pose"][7])

    def heading(a, b):
        (ax, ay), (bx, by) = positions[a], positions[b]
        return math.atan2(bx - ax, by - ay)

    counts = collections.defaultdict(lambda: [0, 0])
    records = os.path.join(args.run, "episodes.jsonl")
    try:
        lines = open(records).read().splitlines()
    except OSError as e:
        sys.exit(f"{records}: {e}")
    for number, line in enumerate(lines, 1):
        r = json.loads(line)
        path_id, style = r["instr_id"].split("_")
        e = episodes.get((r["scan"], path_id))
        if e is None:
            sys.exit(f"{records}:{number}: episode {r['instr_id']} is in none of the --world sets")
        ref, taken = e["path"], r["discrete_path"]
        h = e["heading"]
        for i in range(len(ref) - 1):
            if taken[: i + 1] != ref[: i + 1]:
                break
            turn = heading(ref[i], ref[i + 1]) - h
            deg = abs(math.degrees((turn + math.pi) % (2 * math.pi) - math.pi))
            split = any(lo <= deg < hi for lo, hi in SPLIT_BINS_DEG)
            right = len(taken) > i + 1 and taken[i + 1] == ref[i + 1]
            for key in [(style, split), ("all", split)]:
                counts[key][0] += 1
                counts[key][1] += right
            h = heading(ref[i], ref[i + 1])

    names = {"0": "turn by turn", "1": "room to room", "2": "landmarks", "all": "all"}
    print(f"{'style':<14}{'bins':<10}{'moves':>7}{'right':>8}")
    for (style, split), (n, right) in sorted(counts.items()):
        label = names.get(style, style)
        print(f"{label:<14}{'split' if split else 'unsplit':<10}{n:>7}{right / n:>8.2f}")


if __name__ == "__main__":
    main()

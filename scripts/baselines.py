#!/usr/bin/env python3
"""The baselines that give the shipped MARVAL model's success rate its meaning.

Runs `navbridge eval` on the bundled val_unseen R2R episodes (house0004 and house0005, 120
paths x 3 instructions) with:

  oracle            the reference path (the ceiling);
  random            a uniformly random candidate or STOP at each step;
  walker            language-free: straight ahead to unvisited nodes, STOP after 6 moves;
  marval            agent/models/marval_tiny.pt;
  marval-shuffled   the same model with every path's instructions given to another path
                    (a fixed permutation of the paths, no path keeps its own).

and prints one table row per agent: SR, SPL, nDTW, NE and SR's standard error and 95 %
interval bootstrapped over *paths* (an episode's three instructions share a path, so they are
not independent: resampling instructions understates the error).

  scripts/baselines.py [--navbridge build/bin/navbridge] [--mode teleport|physics]
                       [--out runs/baselines] [--resamples 10000] [--seed 1]
"""

import argparse
import json
import os
import random
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORLDS = ["house0004", "house0005"]


def shuffled_episodes(out_dir, seed):
    """Writes one R2R file with every path's instructions moved to another path."""
    episodes = []
    for w in WORLDS:
        with open(os.path.join(ROOT, "worlds", w, "episodes", "val_unseen_r2r.json")) as f:
            episodes += json.load(f)
    rng = random.Random(seed)
    order = list(range(len(episodes)))
    while True:  # a derangement: no path keeps its own instructions
        rng.shuffle(order)
        if all(i != j for i, j in enumerate(order)):
            break
    shuffled = []
    for i, e in enumerate(episodes):
        s = dict(e)
        s["instructions"] = episodes[order[i]]["instructions"]
        shuffled.append(s)
    path = os.path.join(out_dir, "val_unseen_r2r_shuffled.json")
    with open(path, "w") as f:
        json.dump(shuffled, f)
    return path


def run(navbridge, name, agent, episodes_args, mode, out_dir, seed):
    run_dir = os.path.join(out_dir, name)
    if not os.path.exists(os.path.join(run_dir, "summary.json")):
        cmd = [navbridge, "eval", "--quiet", "--mode", mode, "--agent", agent, "--seed", str(seed),
               "--out", run_dir]
        for w in WORLDS:
            cmd += ["--world", os.path.join(ROOT, "worlds", w)]
        cmd += episodes_args
        if mode != "teleport":
            cmd += ["--robot", os.path.join(ROOT, "configs", "robots", "vlnce.yaml")]
        if os.path.exists(os.path.join(run_dir, "episodes.jsonl")):
            cmd.append("--resume")
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    records = []
    with open(os.path.join(run_dir, "episodes.jsonl")) as f:
        for line in f:
            if line.strip():
                records.append(json.loads(line))
    return records


def value(x):
    return 0.0 if x is None else float(x)


def row(name, records, resamples, seed):
    # Per path: the mean success over its instructions.
    by_path = {}
    for r in records:
        path_id = r["instr_id"].rsplit("_", 1)[0]
        by_path.setdefault(path_id, []).append(value(r["discrete"]["success"]))
    paths = sorted(by_path)
    means = [sum(by_path[p]) / len(by_path[p]) for p in paths]
    rng = random.Random(seed)
    boots = []
    for _ in range(resamples):
        sample = [means[rng.randrange(len(means))] for _ in means]
        boots.append(sum(sample) / len(sample))
    boots.sort()
    mean_b = sum(boots) / len(boots)
    se = (sum((b - mean_b) ** 2 for b in boots) / (len(boots) - 1)) ** 0.5
    lo, hi = boots[int(0.025 * resamples)], boots[int(0.975 * resamples) - 1]
    n = len(records)

    def mean(key):
        return sum(value(r["discrete"][key]) for r in records) / n

    sr = mean("success")
    return (f"| {name} | {n} | {len(paths)} | {sr:.3f} | {mean('spl'):.3f} | {mean('ndtw'):.3f} | "
            f"{mean('navigation_error'):.2f} | {se:.3f} | [{lo:.3f}, {hi:.3f}] |")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--navbridge", default=os.path.join(ROOT, "build", "bin", "navbridge"))
    p.add_argument("--mode", default="teleport", choices=["teleport", "kinematic", "physics"])
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "baselines"))
    p.add_argument("--resamples", type=int, default=10000)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    out = os.path.join(a.out, a.mode)
    os.makedirs(out, exist_ok=True)
    model = "marval:" + os.path.join(ROOT, "agent", "models", "marval_tiny.pt")
    own = ["--episode-set", "val_unseen_r2r"]
    shuffled = ["--episodes", shuffled_episodes(out, a.seed)]
    agents = [("oracle", "oracle", own), ("random", "random", own), ("walker", "walker", own),
              ("marval_tiny, instructions shuffled among paths", model, shuffled),
              ("marval_tiny", model, own)]
    print(f"val_unseen R2R, {a.mode}, --seed {a.seed}; SE and 95 % interval of SR bootstrapped "
          f"over paths ({a.resamples} resamples)\n")
    print("| agent | episodes | paths | SR | SPL | nDTW | NE (m) | SE of SR | 95 % interval |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, agent, episodes in agents:
        records = run(a.navbridge, name.split(",")[0].replace(" ", "_") +
                      ("_shuffled" if episodes is shuffled else ""), agent, episodes, a.mode, out,
                      a.seed)
        print(row(name, records, a.resamples, a.seed))
        sys.stdout.flush()


if __name__ == "__main__":
    main()

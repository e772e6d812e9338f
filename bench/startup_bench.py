#!/usr/bin/env python3
"""Whole-process cost of navbridge commands: wall time, peak memory, libraries loaded.

Each case runs `--repeats` times; the table gives the median wall time, the median peak resident
memory (ru_maxrss of the finished process) and the number of shared objects the process loaded,
counted from the dynamic loader's own trace (LD_DEBUG=files, one extra run), so a library opened
at run time (dlopen) counts too. `torch` says whether libtorch was among them.

    python3 bench/startup_bench.py --build build [--repeats 11] [--json OUT]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cases(exe, tmp):
    demo = os.path.join(ROOT, "worlds", "demo_scoring")
    house = os.path.join(ROOT, "worlds", "house0001")
    physics_out = os.path.join(tmp, "physics")
    return [
        ("navbridge --help", [exe, "--help"]),
        ("navbridge score (36 episodes)",
         [exe, "score", "--connectivity", os.path.join(demo, "connectivity"),
          "--episodes", os.path.join(demo, "episodes.json"),
          "--predictions", os.path.join(demo, "predictions.json")]),
        ("navbridge graph-stats --world house0001", [exe, "graph-stats", "--world", house]),
        ("navbridge eval --help", [exe, "eval", "--help"]),
        ("navbridge eval physics, oracle, 1 episode",
         [exe, "eval", "--world", house, "--episode-set", "val_seen_r2r", "--agent", "oracle",
          "--mode", "physics", "--robot", os.path.join(ROOT, "configs", "robots", "vlnce.yaml"),
          "--max-episodes", "1", "--threads", "1", "--quiet", "--out", physics_out]),
    ]


def run_once(argv, env=None):
    """Wall seconds, peak RSS in MB, and the process's stderr."""
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    _, err = proc.communicate()
    wall = time.perf_counter() - start
    return wall, proc.returncode, err


def peak_rss_mb(argv):
    # wait4 gives the rusage of exactly this child.
    pid = os.fork()
    if pid == 0:
        devnull = os.open(os.devnull, os.O_RDWR)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        try:
            os.execv(argv[0], argv)
        finally:
            os._exit(127)
    _, status, usage = os.wait4(pid, 0)
    return usage.ru_maxrss / 1024.0, os.waitstatus_to_exitcode(status)


def loaded_objects(argv):
    env = dict(os.environ, LD_DEBUG="files")
    _, _, err = run_once(argv, env)
    names = set()
    for line in err.decode(errors="replace").splitlines():
        if "calling init:" in line:
            names.add(line.split("calling init:")[1].strip())
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build folder")
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--json", help="also write the rows here")
    args = ap.parse_args()
    exe = os.path.join(os.path.abspath(args.build), "bin", "navbridge")
    if not os.access(exe, os.X_OK):
        sys.exit(f"startup_bench: no program {exe} (build first)")

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv in cases(exe, tmp):
            walls, rss = [], []
            for i in range(args.repeats):
                if "--out" in argv:
                    subprocess.run(["rm", "-rf", argv[argv.index("--out") + 1]], check=True)
                wall, rc, err = run_once(argv)
                if rc != 0:
                    sys.exit(f"startup_bench: {' '.join(argv)} exited {rc}:\n{err.decode()}")
                walls.append(wall)
                if "--out" in argv:
                    subprocess.run(["rm", "-rf", argv[argv.index("--out") + 1]], check=True)
                mb, _ = peak_rss_mb(argv)
                rss.append(mb)
            if "--out" in argv:
                subprocess.run(["rm", "-rf", argv[argv.index("--out") + 1]], check=True)
            objects = loaded_objects(argv)
            rows.append({
                "case": name,
                "wall_ms_median": 1000.0 * statistics.median(walls),
                "peak_rss_mb_median": statistics.median(rss),
                "shared_objects": len(objects),
                "torch": any("libtorch" in o for o in objects),
            })
            r = rows[-1]
            print(f"{name:45s} {r['wall_ms_median']:8.1f} ms {r['peak_rss_mb_median']:7.1f} MB "
                  f"{r['shared_objects']:4d} objects  torch: {'yes' if r['torch'] else 'no'}",
                  flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()

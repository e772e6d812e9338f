"""navbridge.Session with observations (docs/python.md, "Observations with features"): lookup
features from a feature file come as bytes of little-endian float32, the localised node's
rows, each candidate the row of its direction; without observations, features is None; settings
that cannot be honoured raise ValueError naming the option.

    PYTHONPATH=build/python python3 tests/python/test_session_features.py
"""
import base64
import math
import os
import shutil
import struct
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import navbridge  # noqa: E402

D = 4


def row_values(i):
    # Node i, view v, float d: exact in float32.
    return [i * 100.0 + v + d / 8.0 for v in range(36) for d in range(D)]


def write_tsv(path, scan, viewpoints, skip=None):
    with open(path, "w") as f:
        for i, vp in enumerate(viewpoints):
            if vp == skip:
                continue
            data = struct.pack("<%df" % (36 * D), *row_values(i))
            f.write("%s\t%s\t32\t24\t60\t%s\n" % (scan, vp, base64.b64encode(data).decode()))


def direction_bin(heading, elevation):
    step = int(round((heading % (2 * math.pi)) / (math.pi / 6))) % 12
    level = 0 if elevation < -math.pi / 12 else (2 if elevation > math.pi / 12 else 1)
    return 12 * level + step


def main():
    world = os.path.join(L.WORLDS, "house0001")
    episodes = navbridge.world_episodes(world, "val_seen_r2r")
    worlds = navbridge.Worlds(world)
    scan = episodes[0].scan
    viewpoints = worlds.graph(scan).viewpoints()
    index = {vp: i for i, vp in enumerate(viewpoints)}
    out = tempfile.mkdtemp(prefix="navbridge_session_features_")
    try:
        plain = navbridge.Session(worlds, scan).reset(episodes[0])
        assert plain["features"] is None and plain["off_graph"] is False, plain
        assert all("feature" not in c for c in plain["candidates"])

        tsv = os.path.join(out, "features.tsv")
        write_tsv(tsv, scan, viewpoints)
        s = navbridge.Session(worlds, scan, observations="lookup", feature_file=tsv)
        steps = 0
        for e in episodes[:3]:
            obs = s.reset(e)
            expert = navbridge.DaggerExpert(worlds.graph(scan), e.path)
            while True:
                f = obs["features"]
                assert f["source"] == "lookup" and f["size"] == D, f
                rows = struct.unpack("<%df" % (36 * D), f["views"])
                assert list(rows) == row_values(index[obs["viewpoint"]]), obs["viewpoint"]
                for c in obs["candidates"]:
                    b = direction_bin(obs["heading"] + c["heading"], c["elevation"])
                    got = struct.unpack("<%df" % D, c["feature"])
                    assert got == rows[b * D:(b + 1) * D], (b, got)
                steps += 1
                nxt = expert.next_action(obs["viewpoint"])["next"]
                ids = [c["viewpoint"] for c in obs["candidates"]]
                if not s.step(ids.index(nxt) if nxt in ids else "stop"):
                    break
                obs = s.observation
        assert steps > 3, steps

        partial = os.path.join(out, "partial.tsv")
        write_tsv(partial, scan, viewpoints, skip=viewpoints[2])
        for bad, message in (
                (dict(observations="lookup", feature_file=partial),
                 "%s_%s: no features for this node" % (scan, viewpoints[2])),
                (dict(observations="lookup"), "--feature-file"),
                (dict(feature_file=tsv), "--feature-file: needs --observations lookup"),
                (dict(observations="lookup", feature_file=tsv, features="builtin"), "--features"),
                (dict(observations="sideways"), "--observations")):
            try:
                navbridge.Session(worlds, scan, **bad)
                sys.exit("Session accepted %r" % (bad,))
            except ValueError as err:
                assert message in str(err), (bad, str(err))
        print("session features: %d steps, lookup rows as sent" % steps)
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()

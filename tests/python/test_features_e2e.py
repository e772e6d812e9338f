"""`navbridge features` read back the way agents' own loaders read feature files: the TSV as
EnvDrop / Recurrent-VLN-BERT read it (csv.DictReader with their six field names, base64 of 36 x D
float32) and the HDF5 file as HAMT / DUET read it (h5py, f["<scan>_<viewpoint>"][...] of shape
(36, D)); the keys are every node of the world's graph and both files hold the same values.

    NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_features_e2e.py
"""
import base64
import csv
import json
import os
import struct
import subprocess
import sys
import tempfile

try:
    import h5py
except ImportError:  # python3-h5py is in scripts/lib.sh; another interpreter may lack it
    h5py = None

SOURCE = os.environ.get("NAVBRIDGE_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BINARY = os.environ.get("NAVBRIDGE_BINARY_DIR", os.path.join(SOURCE, "build"))
WORLD = os.path.join(SOURCE, "worlds", "house0001")
TSV_FIELDNAMES = ["scanId", "viewpointId", "image_w", "image_h", "vfov", "features"]
VIEWS = 36


def export(out, fmt, config):
    cmd = [os.path.join(BINARY, "bin", "navbridge"), "features", "--world", WORLD,
           "--render-config", config, "--format", fmt, "--quiet", "--out", out]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert r.returncode == 0, r.stdout


def read_tsv(path):
    """EnvDrop's reader: key "<scan>_<viewpoint>", features reshaped to (36, D)."""
    csv.field_size_limit(sys.maxsize)
    features = {}
    with open(path, "r") as f:
        for item in csv.DictReader(f, delimiter="\t", fieldnames=TSV_FIELDNAMES):
            assert int(item["image_w"]) == 32 and int(item["image_h"]) == 24, item["image_w"]
            assert int(item["vfov"]) == 60, item["vfov"]
            raw = base64.b64decode(item["features"].encode("ascii"))
            n = len(raw) // 4
            assert len(raw) == 4 * n and n % VIEWS == 0, len(raw)
            flat = struct.unpack("<%df" % n, raw)
            d = n // VIEWS
            features[item["scanId"] + "_" + item["viewpointId"]] = [
                list(flat[k * d:(k + 1) * d]) for k in range(VIEWS)]
    return features


def main():
    with open(os.path.join(WORLD, "connectivity.json")) as f:
        keys = {"house0001_" + n["image_id"] for n in json.load(f)}
    with tempfile.TemporaryDirectory() as tmp:
        config = os.path.join(tmp, "small.yaml")
        with open(config, "w") as f:
            f.write("width: 32\nheight: 24\nvfov_deg: 60\n")
        tsv, h5 = os.path.join(tmp, "features.tsv"), os.path.join(tmp, "features.hdf5")
        export(tsv, "tsv", config)
        export(h5, "hdf5", config)

        from_tsv = read_tsv(tsv)
        assert set(from_tsv) == keys, sorted(set(from_tsv) ^ keys)
        for rows in from_tsv.values():
            assert len(rows) == VIEWS and all(len(r) == 128 for r in rows)

        # The features are rendered views, not constants: nodes differ.
        assert len({str(v) for v in from_tsv.values()}) == len(keys)
        if h5py is None:
            print("skipped: h5py is not importable by %s (apt-get install python3-h5py); the "
                  "TSV checks passed" % sys.executable)
            sys.exit(77)
        with h5py.File(h5, "r") as f:
            assert set(f.keys()) == keys, sorted(set(f.keys()) ^ keys)
            assert f.attrs["extractor"] == "builtin", f.attrs["extractor"]
            for key in keys:
                ft = f[key][...]  # HAMT: f[key][...][:, :image_feat_size]
                assert ft.shape == (VIEWS, 128), ft.shape
                assert ft.dtype == "float32", ft.dtype
                assert f[key].attrs["scanId"] + "_" + f[key].attrs["viewpointId"] == key
                assert int(f[key].attrs["image_w"]) == 32 and float(f[key].attrs["vfov"]) == 60.0
                assert ft.tolist() == from_tsv[key], key
    print("features e2e: %d nodes, TSV and HDF5 read back with EnvDrop's and HAMT's shapes"
          % len(keys))


if __name__ == "__main__":
    main()

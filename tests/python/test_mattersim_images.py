"""MatterSim's state.rgb and state.depth: the image at the state's camera equals `navbridge
render` at the same camera pixel for pixel (RGB as BGR, depth in MatterSim's 0.25 mm, as the
PNG's), in teleport (the node's graph camera) and in physics (the body's true camera, its
camera height); the settings that shape them (setRenderingEnabled, setDepthEnabled,
setCameraResolution, setCameraVFOV, discretized angles) are honoured; an observation is rendered
once however often it is read; the renderer is loaded only with the first image (a teleport
run on a connectivity folder maps no embodiment library or OSMesa before); a connectivity folder
reads `<datasetPath>/<scan>/<scan>.glb`, and a scan without a mesh is fine until an image (or a
body) of it is asked for, then a ValueError naming the scan and the paths looked for. Reads the
buffers with memoryview (numpy is not needed; where it is present, np.array(copy=False) too).

    PYTHONPATH=build/python NAVBRIDGE_BINARY_DIR=build python3 tests/python/test_mattersim_images.py
"""
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

sys.path.insert(0, os.path.dirname(__file__))
import r2r_loop as L  # noqa: E402

import MatterSim  # noqa: E402

WORLD = os.path.join(L.WORLDS, "house0001")
VLNCE = os.path.join(L.SOURCE, "configs", "robots", "vlnce.yaml")
WIDTH, HEIGHT, VFOV = 80, 60, 0.8  # small views; 0.8 rad is MatterSim's default


def read_png(path):
    """(width, height, channels, samples) of an 8-bit RGB or 16-bit grey PNG, unfiltered."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        (n,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    channels = {2: 3, 0: 1}[colour]
    bpp = channels * depth // 8
    raw, stride = zlib.decompress(idat), w * bpp
    rows, prev = [], bytearray(stride)
    for r in range(h):
        f, line = raw[r * (stride + 1)], bytearray(raw[r * (stride + 1) + 1:(r + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    pixels = b"".join(rows)
    if depth == 16:
        return w, h, channels, list(struct.unpack(">%dH" % (w * h * channels), pixels))
    return w, h, channels, list(pixels)


def deg(rad):
    return rad * 180.0 / math.pi  # as sim/core/angles.h radToDeg


def render_tool(tmp, world, floor, heading, elevation, robot, config):
    """`navbridge render` of one view at floor point `floor` (RGB list, depth PNG list)."""
    out = tempfile.mkdtemp(dir=tmp)
    pose = ",".join(repr(v) for v in list(floor) + [deg(heading)])
    cmd = [os.path.join(L.BINARY, "bin", "navbridge"), "render", "--world", world, "--pose", pose,
           "--views", "1", "--elevation", repr(deg(elevation)), "--robot", robot,
           "--render-config", config, "--depth", "--out", out]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert r.returncode == 0, (cmd, r.stdout)
    rgb = read_png(os.path.join(out, "rgb_view.png"))
    depth = read_png(os.path.join(out, "depth_view.png"))
    return rgb, depth


def check_equal(state, tool_rgb, tool_depth, what):
    """state.rgb is the tool's RGB as BGR, byte for byte; state.depth its depth PNG, value for
    value (0.25 mm, MatterSim's unit)."""
    w, h, _, rgb = tool_rgb
    view = memoryview(state.rgb)
    assert (view.format, view.shape) == ("B", (h, w, 3)), (what, view.format, view.shape)
    mine = view.tobytes()
    bgr = bytes(v for i in range(0, len(rgb), 3) for v in (rgb[i + 2], rgb[i + 1], rgb[i]))
    if mine != bgr:
        diff = sum(1 for a, b in zip(mine, bgr) if a != b)
        sys.exit("%s: state.rgb differs from navbridge render in %d of %d values" %
                 (what, diff, len(bgr)))
    dview = memoryview(state.depth)
    assert (dview.format, dview.shape) == ("H", (h, w, 1)), (what, dview.format, dview.shape)
    mine = list(dview.cast("B").cast("H"))
    bad = [(a, b) for a, b in zip(mine, tool_depth[3]) if a != b]
    assert not bad, (what, "depth (0.25 mm) differs", bad[:5], len(bad))
    assert sum(1 for a in mine if a > 0) > len(mine) // 2, (what, "the view sees mostly nothing")


def camera_files(tmp, height_m):
    config = os.path.join(tmp, "render.yaml")
    with open(config, "w") as f:
        f.write("width: %d\nheight: %d\nvfov_deg: %r\n" % (WIDTH, HEIGHT, deg(VFOV)))
    robot = os.path.join(tmp, "camera.yaml")
    with open(VLNCE) as f:
        text = f.read().replace("camera_height_m: 1.25", "camera_height_m: %r" % height_m)
    with open(robot, "w") as f:
        f.write(text)
    return config, robot


def make_sim(path, depth=True, rendering=True, discretized=False, dataset=None):
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(path)
    if dataset:
        sim.setDatasetPath(dataset)
    sim.setRenderingEnabled(rendering)
    sim.setDepthEnabled(depth)
    sim.setDiscretizedViewingAngles(discretized)
    sim.setCameraResolution(WIDTH, HEIGHT)
    sim.setCameraVFOV(VFOV)
    sim.setBatchSize(1)
    return sim


def nodes():
    records = json.load(open(os.path.join(WORLD, "connectivity.json")))
    return {r["image_id"]: r for r in records if r["included"]}


def walk(sim, start, steps):
    """newEpisode at `start`, then moves to the first neighbour in view and turns, yielding
    every state."""
    sim.newEpisode(["house0001"], [start], [0.3], [0.1])
    yield sim.getState()[0]
    for k in range(steps):
        s = sim.getState()[0]
        index = 1 if len(s.navigableLocations) > 1 and k % 2 == 0 else 0
        sim.makeAction([index], [0.6], [-0.15 if k % 3 == 0 else 0.05])
        yield sim.getState()[0]


def check_teleport(tmp):
    records = nodes()
    height = {r["height"] for r in records.values()}
    assert len(height) == 1, height  # the bundled worlds' graph cameras are 1.5 m up
    config, robot = camera_files(tmp, height.pop())
    sim = make_sim(WORLD)
    sim.initialize()
    start = sorted(records)[3]
    checked = 0
    for s in walk(sim, start, 4):
        x, y, z, h = s.pose
        loc = s.location
        # The camera is the node's graph camera: the location, MatterSim's float32 position.
        assert (x, y, z) == (loc.x, loc.y, loc.z - records[loc.viewpointId]["height"])
        rgb, dep = render_tool(tmp, WORLD, (x, y, z), s.heading, s.elevation, robot, config)
        check_equal(s, rgb, dep, "teleport step %d at %s" % (s.step, loc.viewpointId))
        checked += 1
    return checked


def check_physics(tmp):
    config, _ = camera_files(tmp, 1.25)
    sim = make_sim(WORLD)
    sim.setEmbodiment("physics", VLNCE)
    sim.initialize()
    start = sorted(nodes())[3]
    checked, off_node = 0, 0
    for s in walk(sim, start, 4):
        x, y, z, _ = s.pose  # the body's true floor point; the camera turns on its own
        loc = s.location
        off_node += (abs(x - loc.x) + abs(y - loc.y)) > 1e-6
        rgb, dep = render_tool(tmp, WORLD, (x, y, z), s.heading, s.elevation, VLNCE, config)
        check_equal(s, rgb, dep, "physics step %d (%s)" % (s.step, s.actionOutcome))
        checked += 1
    assert off_node > 0, "the body stood exactly on its nodes: the test shows nothing physics"
    return checked


def check_settings():
    start = sorted(nodes())[3]
    # Rendering off: None (MatterSim); depth off: None.
    for rendering, depth in ((False, True), (True, False)):
        sim = make_sim(WORLD, depth=depth, rendering=rendering)
        sim.initialize()
        sim.newEpisode(["house0001"], [start], [0.0], [0.0])
        s = sim.getState()[0]
        assert (s.rgb is None) == (not rendering) and s.depth is None, (rendering, depth)
    # Rendered once per observation, however often it is read; a v0.1 copy shares it.
    sim = make_sim(WORLD, discretized=True)
    sim.init()
    sim.newEpisode("house0001", start, 1.0, 0.2)
    a, b = sim.getState(), sim.getState()
    assert a.heading == 2 * math.pi / 12 * 2 and a.elevation == 0.0  # snapped: 60 deg, level
    first = memoryview(a.rgb).tobytes()
    assert memoryview(b.rgb).tobytes() == first and memoryview(a.depth).tobytes()
    assert "rendered 1 images" in sim.timingInfo(), sim.timingInfo()
    # A turn is a new image; the kept copy keeps its old one.
    sim.makeAction(0, 1.0, 0.0)
    turned = memoryview(sim.getState().rgb).tobytes()
    assert turned != first and memoryview(a.rgb).tobytes() == first
    # The camera settings apply from the next observation.
    sim.setCameraResolution(40, 30)
    sim.setCameraVFOV(math.radians(90))
    assert memoryview(sim.getState().rgb).shape == (HEIGHT, WIDTH, 3)
    sim.makeAction(0, 0.0, 0.0)
    assert memoryview(sim.getState().rgb).shape == (30, 40, 3)
    assert memoryview(sim.getState().depth).shape == (30, 40, 1)
    # The buffer is writable and shared, as a cv::Mat's: np.array(state.rgb, copy=False).
    view = memoryview(sim.getState().rgb)
    assert not view.readonly
    try:
        import numpy as np
    except ImportError:  # numpy is no requirement of the module
        np = None
    if np is not None:
        rgb = np.array(sim.getState().rgb, copy=False)
        depth = np.array(sim.getState().depth, copy=False)
        assert (rgb.shape, rgb.dtype, depth.shape, depth.dtype) == \
            ((30, 40, 3), np.uint8, (30, 40, 1), np.uint16), (rgb.dtype, depth.dtype)
        assert rgb.tobytes() == memoryview(sim.getState().rgb).tobytes()
    # A field of view the renderer refuses is a ValueError naming the setters.
    sim.setCameraVFOV(math.radians(170))
    sim.makeAction(0, 0.0, 0.0)
    try:
        sim.getState().rgb
        sys.exit("a 170 degree field of view did not raise")
    except ValueError as e:
        assert "setCameraResolution/setCameraVFOV" in str(e) and "vfov_deg" in str(e), str(e)
    return 5


def check_batch():
    """A batch on two scans: each agent's image is the one a batch-1 simulator shows at the same
    state (one renderer per scan, used in turn)."""
    other = json.load(open(os.path.join(L.WORLDS, "house0002", "connectivity.json")))
    starts = [("house0001", sorted(nodes())[3]),
              ("house0002", sorted(r["image_id"] for r in other if r["included"])[2])]
    batch = make_sim(L.WORLDS)
    batch.setBatchSize(2)
    batch.initialize()
    batch.newEpisode([s for s, _ in starts], [v for _, v in starts], [0.3, 2.0], [0.0, 0.1])
    batch.makeAction([0, 0], [0.6, -0.6], [0.0, 0.0])
    images = [memoryview(s.rgb).tobytes() for s in batch.getState()]
    assert images[0] != images[1]
    for (scan, vp), h, e, image in zip(starts, [0.3, 2.0], [0.0, 0.1], images):
        one = make_sim(L.WORLDS)
        one.initialize()
        one.newEpisode([scan], [vp], [h], [e])
        one.makeAction([0], [0.6 if scan == "house0001" else -0.6], [0.0])
        assert memoryview(one.getState()[0].rgb).tobytes() == image, scan
    return 2


def check_connectivity(tmp):
    """A connectivity folder: images from <datasetPath>/<scan>/<scan>.glb; a scan without a
    mesh (MP3D's ZMojNkEp431 in clients' lists) initialises and runs on the graph, and its
    image is a ValueError naming the scan and the files looked for."""
    conn, scans = os.path.join(tmp, "connectivity"), os.path.join(tmp, "scans")
    os.makedirs(conn)
    os.makedirs(os.path.join(scans, "house0001"))
    shutil.copy(os.path.join(WORLD, "connectivity.json"),
                os.path.join(conn, "house0001_connectivity.json"))
    shutil.copy(os.path.join(L.WORLDS, "house0002", "connectivity.json"),
                os.path.join(conn, "ZMojNkEp431_connectivity.json"))
    with open(os.path.join(conn, "scans.txt"), "w") as f:
        f.write("house0001\nZMojNkEp431\n")
    shutil.copy(os.path.join(WORLD, "house.glb"), os.path.join(scans, "house0001",
                                                               "house0001.glb"))
    start = sorted(nodes())[3]
    sim = make_sim(conn, dataset=scans)
    sim.initialize()
    sim.newEpisode(["house0001"], [start], [0.3], [0.1])
    s = sim.getState()[0]
    # Same graph camera, same mesh: the world folder's image.
    world = make_sim(WORLD)
    world.initialize()
    world.newEpisode(["house0001"], [start], [0.3], [0.1])
    assert memoryview(s.rgb).tobytes() == memoryview(world.getState()[0].rgb).tobytes()
    # Loaded on demand: in a fresh process, a teleport run on the connectivity folder with
    # rendering on maps neither the embodiment library nor OSMesa until an image is read.
    probe = """
import sys, MatterSim
def mapped():
    maps = open("/proc/self/maps").read()
    return ("libnavbridge_python_embodiment" in maps, "libOSMesa" in maps)
sim = MatterSim.Simulator()
sim.setNavGraphPath(sys.argv[1]); sim.setDatasetPath(sys.argv[2]); sim.setBatchSize(1)
sim.initialize()
sim.newEpisode(["house0001"], [sys.argv[3]], [0.3], [0.1])
s = sim.getState()[0]
before = mapped()
s.rgb
print(before, mapped())
"""
    r = subprocess.run([sys.executable, "-c", probe, conn, scans, start], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    assert r.returncode == 0 and r.stdout.split() == ["(False,", "False)", "(True,", "True)"], \
        r.stdout
    other = json.load(open(os.path.join(L.WORLDS, "house0002", "connectivity.json")))
    vp = [r["image_id"] for r in other if r["included"]][0]
    sim.newEpisode(["ZMojNkEp431"], [vp], [0.0], [0.0])
    assert sim.getState()[0].navigableLocations[0].viewpointId == vp
    try:
        sim.getState()[0].rgb
        sys.exit("an image of a scan without a mesh did not raise")
    except ValueError as e:
        msg = str(e)
        looked = os.path.join(scans, "ZMojNkEp431", "ZMojNkEp431")
        assert "for scan ZMojNkEp431" in msg, msg
        assert looked + ".glb" in msg and looked + ".ply" in msg, msg
    return 3


def main():
    with tempfile.TemporaryDirectory() as tmp:
        teleport = check_teleport(tmp)
        physics = check_physics(tmp)
        settings = check_settings() + check_batch()
        conn = check_connectivity(tmp)
    print("OK: state.rgb/depth equal navbridge render at %d teleport and %d physics states; "
          "%d settings checks; %d connectivity-folder checks" % (teleport, physics, settings, conn))
    return 0


if __name__ == "__main__":
    sys.exit(main())

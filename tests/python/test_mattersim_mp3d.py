"""test_mattersim_teleport on the real Matterport3D graphs (skips when ../shared is absent)."""
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import test_mattersim_teleport  # noqa: E402

sys.exit(test_mattersim_teleport.main("mp3d"))

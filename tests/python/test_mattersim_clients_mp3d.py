"""test_mattersim_clients on the real Matterport3D graphs (skips when ../shared is absent)."""
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import test_mattersim_clients  # noqa: E402

sys.exit(test_mattersim_clients.main("mp3d"))

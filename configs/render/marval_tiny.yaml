# The views agent/models/marval_tiny.pt was trained on (navbridge.MarvalPolicy(...).views):
# 112 x 112 at a 60-degree vertical field of view, the renderer's other defaults. With
# --features semantic and --candidates body-camera, an external agent is sent exactly what the
# built-in marval: agent reads (docs/examples/marval_agent.py).
width: 112
height: 112
vfov_deg: 60

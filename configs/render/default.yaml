# Renderer settings (sim/render/render.h, docs/rendering.md): 36 views of 224 x 224 at a 60-degree
# vertical field of view, resampled from a cube map rendered once per pose.
width: 224
height: 224
vfov_deg: 60
near_m: 0.05
far_m: 100
panorama: cube_map
cube_face_px: 0
equirect_width: 1024
cull_back_faces: true
textures: true

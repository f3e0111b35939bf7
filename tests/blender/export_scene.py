"""Run inside Blender: builds a scene by script (a ground, an emitter with
a smoke particle system animated over 5 frames, the camera and light of
the factory scene), enables the add-on and exports it with Blender's glTF
exporter. Writes OUT.gltf and OUT.expected.json (each particle's world
position, glTF axes, and size at the first and last frame).

blender -b --factory-startup --python-exit-code 1 --python export_scene.py -- ADDON.py OUT.gltf"""
import json, os, sys

import bpy

addon, out = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.preferences.addon_install(filepath=os.path.abspath(addon), overwrite=True)
bpy.ops.preferences.addon_enable(module=os.path.splitext(os.path.basename(addon))[0])

sc = bpy.context.scene
bpy.data.objects.remove(bpy.data.objects["Cube"])
bpy.ops.mesh.primitive_plane_add(size=10, location=(0, 0, 0))
bpy.ops.mesh.primitive_ico_sphere_add(radius=1, location=(0, 0, 1.2))
em = bpy.context.active_object
em.name = "emitter"
em.hide_render = False
em.modifiers.new("smoke", "PARTICLE_SYSTEM")
st = em.particle_systems[0].settings
st.count, st.frame_start, st.frame_end, st.lifetime = 25, 1, 1, 1000
st.particle_size, st.normal_factor = 0.35, 1.5
st.effector_weights.gravity = 0.0
st["sbv_kind"], st["sbv_density"], st["sbv_albedo"] = "smoke", 2.0, 0.6
sc.frame_start, sc.frame_end = 1, 5
cam = bpy.data.objects["Camera"]
cam.location, cam.rotation_euler = (0.0, -9.0, 3.0), (1.35, 0.0, 0.0)

expected = {}
for f in (sc.frame_start, sc.frame_end):
    sc.frame_set(f)
    ev = em.evaluated_get(bpy.context.evaluated_depsgraph_get())
    expected[str(f)] = [[p.location[0], p.location[2], -p.location[1], p.size] for p in ev.particle_systems[0].particles]
sc.frame_set(sc.frame_start)
expected["fps"] = sc.render.fps / sc.render.fps_base
bpy.ops.export_scene.gltf(filepath=out, export_format="GLTF_EMBEDDED", export_cameras=True, export_lights=True,
                          export_animations=True, export_apply=True)
with open(os.path.splitext(out)[0] + ".expected.json", "w") as f:
    json.dump(expected, f)
print("exported", out)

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


def geometry_nodes(obj, build):
    """A geometry-nodes modifier on obj: build(tree, input, output)."""
    tree = bpy.data.node_groups.new(obj.name + ".nodes", "GeometryNodeTree")
    tree.inputs.new("NodeSocketGeometry", "Geometry")
    tree.outputs.new("NodeSocketGeometry", "Geometry")
    build(tree, tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput"))
    obj.modifiers.new("nodes", "NODES").node_group = tree


# A point cloud: a grid's vertices as points of radius 0.2 (dust).
bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, size=3, location=(-3, 1, 0.5))
cloud = bpy.context.active_object
cloud.name = "cloud"
cloud_points = [tuple(cloud.matrix_world @ v.co) for v in cloud.data.vertices]
cloud["sbv_kind"], cloud["sbv_density"] = "dust", 0.5


def to_points(tree, gi, go):
    m2p = tree.nodes.new("GeometryNodeMeshToPoints")
    m2p.inputs["Radius"].default_value = 0.2
    tree.links.new(gi.outputs[0], m2p.inputs["Mesh"])
    tree.links.new(m2p.outputs[0], go.inputs[0])


geometry_nodes(cloud, to_points)
# Instances on points: a prototype ico sphere (radius 0.15, marked with
# sbv_kind) on another grid's vertices, scaled 2.
bpy.ops.mesh.primitive_ico_sphere_add(radius=0.15, location=(0, 0, -20))
proto = bpy.context.active_object
proto.name = "puff"
proto["sbv_kind"], proto["sbv_density"] = "smoke", 3.0
bpy.ops.mesh.primitive_grid_add(x_subdivisions=2, y_subdivisions=2, size=2, location=(3, 0, 1))
host = bpy.context.active_object
host.name = "host"
host_points = [tuple(host.matrix_world @ v.co) for v in host.data.vertices]


def instance(tree, gi, go):
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = proto
    info.inputs["As Instance"].default_value = True
    iop = tree.nodes.new("GeometryNodeInstanceOnPoints")
    iop.inputs["Scale"].default_value = (2.0, 2.0, 2.0)
    tree.links.new(gi.outputs[0], iop.inputs["Points"])
    tree.links.new(info.outputs["Geometry"], iop.inputs["Instance"])
    tree.links.new(iop.outputs[0], go.inputs[0])


geometry_nodes(host, instance)
yup = lambda p: [p[0], p[2], -p[1]]
expected_static = {"cloud": [yup(p) + [0.2] for p in cloud_points], "host": [yup(p) + [0.3] for p in host_points]}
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
expected.update(expected_static)
bpy.ops.export_scene.gltf(filepath=out, export_format="GLTF_EMBEDDED", export_cameras=True, export_lights=True,
                          export_animations=True, export_apply=True)
with open(os.path.splitext(out)[0] + ".expected.json", "w") as f:
    json.dump(expected, f)
print("exported", out)

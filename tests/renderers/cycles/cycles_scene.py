"""Run inside Blender: builds a scene of absorbing spheres over opaque
meshes, renders it with Cycles on the CPU (each pixel about one centre
ray) and exports it for sbv with the sbv particles add-on, through
Blender's own glTF exporter.

blender -b --factory-startup --python-exit-code 1 --python cycles_scene.py -- ADDON.py OUT_DIR [segments=N] [slip=density]

Writes OUT_DIR/scene.gltf (for sbv) and OUT_DIR/cycles.exr (R = G = B =
the particles' transmittance: every mesh and the world emit 1, the
spheres only absorb). The spheres are instances (geometry nodes'
Instance on Points) of two prototype UV spheres of radius 1 (N x N/2
segments, default 64), marked with `sbv_kind` and `sbv_density` for the add-on; their
Volume Absorption has density tau and colour black, so the absorption
coefficient is tau (Cycles: density x (1 - colour)) and the optical depth
of a chord is tau times its length: sbv's `constant` density model.
slip=density: the Cycles volumes get twice the density the export says
(a negative control).
"""
import math
import os
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
addon, out = args[0], args[1]
opts = dict(a.split("=", 1) for a in args[2:])
segments, slip = int(opts.get("segments", 64)), opts.get("slip", "")
os.makedirs(out, exist_ok=True)
bpy.ops.preferences.addon_install(filepath=os.path.abspath(addon), overwrite=True)
bpy.ops.preferences.addon_enable(module=os.path.splitext(os.path.basename(addon))[0])

for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
sc = bpy.context.scene


def material(name, build):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    for n in list(nodes):
        nodes.remove(n)
    out_node = nodes.new("ShaderNodeOutputMaterial")
    build(nodes, links, out_node)
    return m


def emission(nodes, links, out_node):
    e = nodes.new("ShaderNodeEmission")
    e.inputs["Color"].default_value = (1, 1, 1, 1)
    e.inputs["Strength"].default_value = 1.0
    links.new(e.outputs[0], out_node.inputs["Surface"])


def absorption(tau):
    def build(nodes, links, out_node):
        a = nodes.new("ShaderNodeVolumeAbsorption")
        a.inputs["Color"].default_value = (0, 0, 0, 1)
        a.inputs["Density"].default_value = tau
        links.new(a.outputs[0], out_node.inputs["Volume"])
    return build


# The opaque scene: a ground and a wall, both emitting 1.
white = material("white", emission)
bpy.ops.mesh.primitive_plane_add(size=8, location=(0, 0, 0))
ground = bpy.context.active_object
ground.name = "ground"
bpy.ops.mesh.primitive_plane_add(size=8, location=(0, 1.5, 2), rotation=(math.pi / 2, 0, 0))
wall = bpy.context.active_object
wall.name = "wall"
for o in (ground, wall):
    o.data.materials.append(white)

# Two media, each a prototype UV sphere of radius 1 far below the view,
# instanced on a host's vertices at scale = the spheres' radius.
media = [
    # tau, radius, centres: on the ground (cut by it), against the wall
    # (cut by it), free, and overlapping each other.
    (1.5, 0.55, [(-1.6, -0.4, 0.2), (-0.5, 1.3, 1.1), (0.9, -0.6, 0.9), (1.4, -0.2, 1.2)]),
    (0.6, 0.8, [(0.2, 0.3, 0.5), (-1.1, -0.9, 1.4), (1.9, 1.2, 0.3)]),
]
for k, (tau, radius, centres) in enumerate(media):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=segments, ring_count=segments // 2, radius=1.0, location=(0, 0, -50 - 5 * k))
    proto = bpy.context.active_object
    proto.name = f"medium{k}"
    proto["sbv_kind"], proto["sbv_density"], proto["sbv_albedo"] = "smoke", tau, 0.0
    proto.data.materials.append(material(f"medium{k}", absorption(tau * (2 if slip == "density" else 1))))
    proto.hide_render = True
    mesh = bpy.data.meshes.new(f"host{k}")
    mesh.from_pydata(centres, [], [])
    host = bpy.data.objects.new(f"host{k}", mesh)
    sc.collection.objects.link(host)
    tree = bpy.data.node_groups.new(f"host{k}.nodes", "GeometryNodeTree")
    tree.inputs.new("NodeSocketGeometry", "Geometry")
    tree.outputs.new("NodeSocketGeometry", "Geometry")
    gi, go = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = proto
    info.inputs["As Instance"].default_value = True
    iop = tree.nodes.new("GeometryNodeInstanceOnPoints")
    iop.inputs["Scale"].default_value = (radius, radius, radius)
    tree.links.new(gi.outputs[0], iop.inputs["Points"])
    tree.links.new(info.outputs["Geometry"], iop.inputs["Instance"])
    tree.links.new(iop.outputs[0], go.inputs[0])
    host.modifiers.new("nodes", "NODES").node_group = tree

# The camera: no particle near its near plane.
cam_data = bpy.data.cameras.new("camera")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(40)
cam_data.clip_start = 0.1
cam = bpy.data.objects.new("camera", cam_data)
sc.collection.objects.link(cam)
cam.location, cam.rotation_euler = (0.0, -7.0, 1.8), (math.radians(86), 0.0, 0.0)
sc.camera = cam

# Cycles, CPU, one sample a pixel through a tiny pixel filter; the world emits 1.
sc.render.engine = "CYCLES"
sc.cycles.device = "CPU"
sc.cycles.samples = 1
sc.cycles.use_denoising = False
sc.cycles.use_adaptive_sampling = False
sc.cycles.seed = 0
sc.cycles.max_bounces = 256
sc.cycles.transparent_max_bounces = 256
sc.cycles.volume_bounces = 0
sc.cycles.filter_width = 0.01
sc.render.filter_size = 0.01
sc.render.film_transparent = False
sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 96, 64, 100
sc.view_settings.view_transform = "Standard"
sc.view_settings.look = "None"
world = bpy.data.worlds.new("white")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (1, 1, 1, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
sc.world = world
sc.render.image_settings.file_format = "OPEN_EXR"
sc.render.image_settings.color_mode = "RGB"
sc.render.image_settings.color_depth = "32"
sc.render.image_settings.exr_codec = "ZIP"
sc.render.filepath = os.path.join(out, "cycles.exr")
bpy.ops.render.render(write_still=True)
bpy.ops.export_scene.gltf(filepath=os.path.join(out, "scene.gltf"), export_format="GLTF_EMBEDDED", export_cameras=True,
                          export_lights=False, export_animations=False, export_apply=True)
print("wrote", os.path.join(out, "cycles.exr"), os.path.join(out, "scene.gltf"))

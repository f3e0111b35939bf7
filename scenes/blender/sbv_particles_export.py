"""Blender add-on: exports particle systems and point clouds as glTF
SBV_particles, through the hooks of Blender's own glTF exporter, so that
sbv can validate the scene (docs/your-own-scene.md, "From Blender").

Install: Edit > Preferences > Add-ons > Install..., pick this file, tick
"Import-Export: sbv particles"; then File > Export > glTF 2.0 writes, next
to the meshes, cameras, lights and animations the exporter writes itself:

* every emitter particle system of an exported object, each particle a
  sphere of radius = its size (Blender's particle Size) at its location;
* every point cloud (geometry nodes' points, evaluated), radius = its
  `radius` attribute;
* every instance (geometry nodes' Instance on Points) of a prototype
  object that has the custom property `sbv_kind`: a sphere at the
  instance's origin, radius = the prototype's farthest vertex from its
  origin times the instance's scale;

each as one POINTS primitive with the SBV_particles extension, on a root
node in world space (converted to glTF's +Y up as the exporter converts).
With "Animation" ticked, every frame of the scene's range is a keyframe:
one morph target per frame and a weights animation that selects it, so a
particle moves linearly between frames and a particle not alive has
radius 0 (sbv draws nothing of it). The medium comes from custom
properties on the particle settings (or on the point cloud's object):
`sbv_kind` ("smoke", "dust", "fire"; default smoke), `sbv_density` (tau
per unit length, default 1), `sbv_albedo`, `sbv_g`, `sbv_temperature`
(kelvin, required for fire).
"""

bl_info = {
    "name": "sbv particles (SBV_particles glTF export)",
    "author": "sbv",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "File > Export > glTF 2.0",
    "description": "Exports particle systems and point clouds as SBV_particles spheres for sbv",
    "category": "Import-Export",
}

import struct

import bpy


def _settings(holder):
    """The medium from custom properties (ID properties) of `holder`."""
    get = lambda k, d: holder[k] if holder is not None and k in holder.keys() else d
    kind = str(get("sbv_kind", "smoke"))
    if kind not in ("smoke", "dust", "fire"):
        raise ValueError(f"{holder.name}: sbv_kind is {kind!r}: expected smoke, dust or fire")
    s = {"kind": kind, "density": float(get("sbv_density", 1.0)), "g": float(get("sbv_g", 0.0))}
    if "sbv_albedo" in (holder.keys() if holder is not None else []):
        s["albedo"] = float(get("sbv_albedo", 0.0))
    if kind == "fire" or "sbv_temperature" in (holder.keys() if holder is not None else []):
        if holder is None or "sbv_temperature" not in holder.keys():
            raise ValueError(f"{holder.name if holder else 'points'}: fire needs the custom property sbv_temperature (kelvin)")
        s["temperature"] = float(get("sbv_temperature", 0.0))
    return s


def _yup(p, export_settings):
    x, y, z = p
    return (x, z, -y) if export_settings.get("gltf_yup", True) else (x, y, z)


def _prototype_radius(obj):
    """An instanced prototype's radius: its farthest vertex from its origin
    (a mesh), else half its largest dimension."""
    if obj.type == "MESH" and len(obj.data.vertices):
        return max(v.co.length for v in obj.data.vertices)
    return max(obj.dimensions) / 2 or 1.0


def _sample(scene, frames, export_settings):
    """Every system's particles at each frame: {key: (name, settings, [[(pos, radius)] per frame])}."""
    systems = {}
    for k, frame in enumerate(frames):
        scene.frame_set(frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for obj in scene.objects:
            if obj.hide_render:
                continue
            ev = obj.evaluated_get(depsgraph)
            for ps in getattr(ev, "particle_systems", []):
                if ps.settings.type != "EMITTER":
                    continue
                key = ("ps", obj.name, ps.name)
                parts = [(_yup(p.location, export_settings), p.size if p.alive_state == "ALIVE" else 0.0) for p in ps.particles]
                systems.setdefault(key, (f"{obj.name}.{ps.name}", _settings(ps.settings), [[] for _ in frames]))[2][k] = parts
        for inst in depsgraph.object_instances:
            o = inst.object
            if o.type != "POINTCLOUD" and inst.is_instance and inst.particle_system is None and "sbv_kind" in o.original.keys():
                # An instance of a prototype marked with sbv_kind (geometry
                # nodes' Instance on Points): a sphere of the prototype's
                # radius about its origin, scaled as the instance is.
                proto = o.original
                key = ("inst", inst.parent.name if inst.parent else "", proto.name)
                m = inst.matrix_world
                scale = abs(m.to_3x3().determinant()) ** (1 / 3)
                parts = (_yup(m.translation, export_settings), _prototype_radius(proto) * scale)
                entry = systems.setdefault(key, (f"{key[1]}.{proto.name}", _settings(proto), [[] for _ in frames]))
                entry[2][k].append(parts)
                continue
            if o.type != "POINTCLOUD":
                continue
            key = ("pc", inst.parent.name if inst.parent else o.name)
            m = inst.matrix_world
            pts = o.data
            radius = pts.attributes["radius"].data if "radius" in pts.attributes else None
            scale = m.to_scale()
            s = (abs(scale[0] * scale[1] * scale[2])) ** (1 / 3)
            parts = [(_yup(m @ pts.points[i].co, export_settings), (radius[i].value if radius else 0.05) * s) for i in range(len(pts.points))]
            holder = inst.parent if inst.parent else o
            systems.setdefault(key, (f"{key[1]}.points", _settings(holder), [[] for _ in frames]))[2][k] = parts
    return systems


def _accessor(values, ncomp, gltf2_io, constants, binary, with_bounds=False):
    flat = [float(v) for t in values for v in (t if ncomp > 1 else (t,))]
    mn = mx = None
    if with_bounds and values:
        mn = [min(flat[c::ncomp]) for c in range(ncomp)]
        mx = [max(flat[c::ncomp]) for c in range(ncomp)]
    types = {1: constants.DataType.Scalar, 3: constants.DataType.Vec3}
    return gltf2_io.Accessor(
        buffer_view=binary.BinaryData(struct.pack("<%df" % len(flat), *flat), constants.BufferViewTarget.ARRAY_BUFFER if ncomp > 1 or not with_bounds else None),
        byte_offset=None, component_type=constants.ComponentType.Float, count=len(values), extensions=None, extras=None,
        max=mx, min=mn, name=None, normalized=None, sparse=None, type=types[ncomp])


class glTF2ExportUserExtension:
    """The glTF exporter calls gather_scene_hook once per scene and
    gather_gltf_hook once at the end (io_scene_gltf2's user extensions)."""

    def __init__(self):
        from io_scene_gltf2.io.com import gltf2_io, gltf2_io_constants
        from io_scene_gltf2.io.com.gltf2_io_extensions import Extension
        from io_scene_gltf2.io.exp import gltf2_io_binary_data
        self.io, self.const, self.Extension, self.binary = gltf2_io, gltf2_io_constants, Extension, gltf2_io_binary_data
        self.animations = []

    def gather_scene_hook(self, gltf2_scene, blender_scene, export_settings):
        animate = export_settings.get("gltf_animations", False)
        now = blender_scene.frame_current
        frames = list(range(blender_scene.frame_start, blender_scene.frame_end + 1, max(blender_scene.frame_step, 1))) if animate else [now]
        try:
            systems = _sample(blender_scene, frames, export_settings)
        finally:
            blender_scene.frame_set(now)
        fps = blender_scene.render.fps / blender_scene.render.fps_base
        for name, s, per_frame in systems.values():
            node = self._system(name, s, per_frame, frames, fps)
            if node is not None:
                gltf2_scene.nodes.append(node)

    def _system(self, name, s, per_frame, frames, fps):
        io, const, binary = self.io, self.const, self.binary
        n = max(len(f) for f in per_frame)
        if n == 0:
            return None
        # A particle's rest state: where and how large it is when first alive.
        rest = []
        for i in range(n):
            at = [f[i] for f in per_frame if i < len(f)]
            alive = [a for a in at if a[1] > 0]
            rest.append(alive[0] if alive else (at[0][0] if at else (0.0, 0.0, 0.0), 1e-6))
        frame_of = lambda f: [f[i] if i < len(f) else (rest[i][0], 0.0) for i in range(n)]
        attrs = {
            "POSITION": _accessor([r[0] for r in rest], 3, io, const, binary, True),
            "_SBV_RADIUS": _accessor([max(r[1], 1e-6) for r in rest], 1, io, const, binary),
            "_SBV_DENSITY": _accessor([s["density"]] * n, 1, io, const, binary),
        }
        if "albedo" in s:
            attrs["_SBV_ALBEDO"] = _accessor([s["albedo"]] * n, 1, io, const, binary)
        if "temperature" in s:
            attrs["_SBV_TEMPERATURE"] = _accessor([s["temperature"]] * n, 1, io, const, binary)
        targets = None
        static = all(frame_of(f) == frame_of(per_frame[0]) for f in per_frame)
        if len(frames) > 1 and not static:
            targets = []
            for f in per_frame:
                cur = frame_of(f)
                dp = [tuple(c[0][k] - r[0][k] for k in range(3)) for c, r in zip(cur, rest)]
                dr = [c[1] - max(r[1], 1e-6) for c, r in zip(cur, rest)]
                targets.append({"POSITION": _accessor(dp, 3, io, const, binary, True), "_SBV_RADIUS": _accessor(dr, 1, io, const, binary)})
        params = {"kind": s["kind"], "g": s["g"]}
        prim = io.MeshPrimitive(attributes=attrs, extensions={"SBV_particles": self.Extension("SBV_particles", params, False)},
                                extras=None, indices=None, material=None, mode=0, targets=targets)
        weights = [1.0] + [0.0] * (len(frames) - 1) if targets else None
        mesh = io.Mesh(extensions=None, extras=None, name=name, primitives=[prim], weights=weights)
        node = io.Node(camera=None, children=[], extensions=None, extras=None, matrix=None, mesh=mesh, name=name, rotation=None,
                       scale=None, skin=None, translation=None, weights=None)
        if targets:
            k = len(frames)
            times = [(f - frames[0]) / fps for f in frames]
            w = [1.0 if j == i else 0.0 for i in range(k) for j in range(k)]
            tin = _accessor(times, 1, io, const, binary, True)
            tin.buffer_view.bufferViewTarget = None
            wout = _accessor(w, 1, io, const, binary)
            wout.buffer_view.bufferViewTarget = None
            sampler = io.AnimationSampler(extensions=None, extras=None, input=tin, interpolation="LINEAR", output=wout)
            target = io.AnimationChannelTarget(extensions=None, extras=None, node=node, path="weights")
            channel = io.AnimationChannel(extensions=None, extras=None, sampler=0, target=target)
            self.animations.append(io.Animation(channels=[channel], extensions=None, extras=None, name=name, samplers=[sampler]))
        return node

    def gather_gltf_hook(self, active_scene_idx, scenes, animations, export_settings):
        animations.extend(self.animations)
        self.animations = []


def register():
    pass


def unregister():
    pass

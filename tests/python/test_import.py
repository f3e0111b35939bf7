"""sbv import: PLY (ASCII, binary little and big endian, the 3D Gaussian
splatting layout) and CSV against particles computed by hand here, and
malformed files refused at their line or vertex.

Usage: test_import.py SBV OUT_DIR (PYTHONPATH holds the module)."""
import math, os, struct, subprocess, sys

import sbv

SBV, OUT = sys.argv[1], sys.argv[2]
os.makedirs(OUT, exist_ok=True)
DUCK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes", "duck-smoke", "duck-smoke.gltf")


def check(ok, what):
    if not ok:
        print("FAIL", what)
        sys.exit(1)
    print("ok  ", what)


def run_import(points, *args):
    out = os.path.join(OUT, os.path.basename(points) + ".gltf")
    r = subprocess.run([SBV, "import", points, "--out", out, *args], capture_output=True, text=True)
    return r, out


def system(out):
    s = sbv.load(out).particle_systems
    return s[-1]


def close(a, b, rel=1e-6):
    return all(abs(x - y) <= rel * max(1.0, abs(y)) for x, y in zip(a, b)) and len(a) == len(b)


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


sig = lambda x: 1 / (1 + math.exp(-x))
lum = lambda r, g, b: 0.2126 * r + 0.7152 * g + 0.0722 * b

# ---- CSV: opacity and colour columns, an ignored id ------------------------
rows = [(1, 0.0, 0.5, -1.0, 0.4, 0.3, 0.2, 0.4, 0.9), (2, 1.5, -0.25, 0.0, 0.8, 0.95, 1.0, 0.0, 0.5), (3, -2.0, 0.0, 1.0, 0.25, 0.0, 0.1, 0.1, 0.1)]
csv = os.path.join(OUT, "points.csv")
with open(csv, "w") as f:
    f.write("# exported by a simulation\nid, x, y, z, radius, opacity, red, green, blue\n")
    for r in rows:
        f.write(",".join(str(v) for v in r) + "\n")
r, out = run_import(csv)
check(r.returncode == 0, "csv imports: " + r.stderr.strip())
print(r.stdout.strip())
s = system(out)
want_tau = [-math.log1p(-a) / (2 * rad) for (_, _, _, _, rad, a, *_) in rows]
check(close(s["positions"].ravel().tolist(), [f32(v) for r_ in rows for v in r_[1:4]]), "csv: positions")
check(close(s["radius"].tolist(), [f32(r_[4]) for r_ in rows]), "csv: radius")
check(close(s["density"].tolist(), want_tau), "csv: density = -ln(1 - opacity) / (2 r)")
check(close(s["albedo"].tolist(), [lum(*r_[6:9]) for r_ in rows]), "csv: albedo = luminance of the colour")
check("read past: id" in r.stdout, "csv: the id column is listed as read past")

# ---- PLY, binary little endian, as 3D Gaussian splatting writes it ----------
names = ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2", "f_rest_0", "opacity", "scale_0", "scale_1", "scale_2",
         "rot_0", "rot_1", "rot_2", "rot_3"]
splats = [[0.1, 0.2, 0.3, 0, 0, 0, 0.5, -0.2, 1.0, 0.3, 2.0, -1.0, -1.2, -0.8, 1, 0, 0, 0],
          [-1.0, 0.0, 2.0, 0, 0, 0, -3.0, 0.0, 0.1, 0.0, -0.5, -2.0, -2.0, -2.0, 0.7, 0.7, 0, 0]]
ply = os.path.join(OUT, "splats.ply")
with open(ply, "wb") as f:
    head = "ply\nformat binary_little_endian 1.0\ncomment 3dgs\nelement vertex %d\n" % len(splats)
    head += "".join("property float %s\n" % n for n in names) + "end_header\n"
    f.write(head.encode())
    for sp in splats:
        f.write(struct.pack("<%df" % len(names), *sp))


def splat_expect(sigmas):
    out = []
    for sp in splats:
        sp = [f32(v) for v in sp]
        rad = sigmas * math.exp((sp[11] + sp[12] + sp[13]) / 3)
        a = sig(sp[10])
        col = [min(max(0.5 + 0.28209479177387814 * c, 0), 1) for c in sp[6:9]]
        out.append((rad, -math.log1p(-a) / (2 * rad), lum(*col)))
    return out


r, out = run_import(ply)
check(r.returncode == 0, "3dgs ply imports: " + r.stderr.strip())
print(r.stdout.strip())
s = system(out)
e = splat_expect(3.0)
check(close(s["radius"].tolist(), [x[0] for x in e]), "3dgs: radius = 3 exp(mean scale)")
check(close(s["density"].tolist(), [x[1] for x in e]), "3dgs: density from sigmoid(opacity)")
check(close(s["albedo"].tolist(), [x[2] for x in e]), "3dgs: albedo = luminance of 0.5 + C0 f_dc")
check(not close(s["radius"].tolist(), [x[0] for x in splat_expect(2.0)]), "control: a 2-sigma mapping differs")
r, out = run_import(ply, "--sigmas", "2")
check(close(system(out)["radius"].tolist(), [x[0] for x in splat_expect(2.0)]), "3dgs: --sigmas 2")

# ---- PLY ASCII with uchar colour and faces; big endian with faces first ----
ascii = os.path.join(OUT, "ascii.ply")
with open(ascii, "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float density\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0 255 0 0 1.5\n1 2 3 0 255 0 0.25\n3 0 1 1\n")
r, out = run_import(ascii, "--radius", "0.5", "--kind", "dust")
check(r.returncode == 0, "ascii ply imports: " + r.stderr.strip())
s = system(out)
check(s["kind"] == "dust" and close(s["radius"].tolist(), [0.5, 0.5]) and close(s["density"].tolist(), [1.5, 0.25]), "ascii: --radius, density")
check(close(s["albedo"].tolist(), [0.2126, 0.7152]), "ascii: uchar colour / 255 as luminance")
big = os.path.join(OUT, "big.ply")
with open(big, "wb") as f:
    f.write(b"ply\nformat binary_big_endian 1.0\nelement face 2\nproperty list uchar int vertex_indices\n"
            b"element vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty double radius\n"
            b"property double temperature\nend_header\n")
    f.write(struct.pack(">B3i", 3, 0, 1, 1) + struct.pack(">B4i", 4, 0, 1, 1, 0))
    f.write(struct.pack(">5d", 1.0, 2.0, 3.0, 0.75, 1200.0) + struct.pack(">5d", -1.0, 0.0, 0.5, 0.25, 1400.0))
r, out = run_import(big, "--kind", "fire", "--density", "2")
check(r.returncode == 0, "big-endian ply with faces before the vertices imports: " + r.stderr.strip())
s = system(out)
check(close(s["positions"].ravel().tolist(), [1, 2, 3, -1, 0, 0.5]) and close(s["temperature"].tolist(), [1200, 1400]) and
      close(s["radius"].tolist(), [0.75, 0.25]), "big endian: positions, radius, temperature")

# ---- with an opaque scene and a camera; validated --------------------------
r, out = run_import(csv, "--scene", DUCK, "--camera", "eye=0,1.5,6:target=0,0.3,0:yfov=40")
check(r.returncode == 0, "csv into the duck's scene with a camera: " + r.stderr.strip())
info = sbv.load(out).info()
check(info["triangles"] == sbv.load(DUCK).info()["triangles"] and any(c["name"] == "import" for c in info["cameras"]),
      "the base's meshes kept, the camera added")
v = subprocess.run([SBV, "validate", out, "--camera", "import", "--size", "32x32", "--metrics", "pixel", "--methods", "spherical-exact",
                    "--out", os.path.join(OUT, "validate")], capture_output=True, text=True)
check(v.returncode == 0, "sbv validate runs on the imported scene: " + v.stderr.strip()[-200:])

# ---- malformed files: refused at their line or vertex ----------------------
def bad(name, text, where, *args):
    path = os.path.join(OUT, name)
    with open(path, "wb") as f:
        f.write(text if isinstance(text, bytes) else text.encode())
    r, out = run_import(path, *args)
    msg = r.stderr.strip()
    check(r.returncode != 0 and where in msg and not os.path.exists(out), f"refused {name}: {msg}")


bad("badnumber.csv", "x,y,z,radius,density\n0,0,0,1,1\n1,1,1,1,1\n2,2,two,1,1\n", "badnumber.csv: line 4: column z: \"two\" is not a number")
bad("fields.csv", "x,y,z,radius,density\n0,0,0,1\n", "fields.csv: line 2: expected 5 fields")
bad("noz.csv", "x,y,radius\n0,0,1\n", "noz.csv: line 1: no column \"z\"")
bad("twice.csv", "x,y,z,x,radius,density\n0,0,0,0,1,1\n", "appears twice")
bad("negative.csv", "x,y,z,radius,density\n0,0,0,1,1\n0,0,0,-1,1\n", "negative.csv: line 3: column radius is -1")
bad("opacity.csv", "x,y,z,radius,opacity\n0,0,0,1,1.5\n", "line 2: column opacity is 1.5: expected an opacity in [0, 1]")
bad("noradius.csv", "x,y,z,density\n0,0,0,1\n", "no radius column")
bad("truncated.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    b"property float radius\nproperty float density\nend_header\n" + struct.pack("<10f", *range(10)) + b"\0\0", "truncated.ply: vertex 2: the file ends")
bad("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty half y\nend_header\n", "type.ply: line 5: property type \"half\"")
bad("badascii.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float radius\n"
    "property float density\nend_header\n0 0 0 1 1\n0 0 nan? 1 1\n", "line 11: property z")
bad("notply.ply", "plx\n", "notply.ply: line 1: expected a PLY file")
bad("camera.csv", "x,y,z,radius,density\n0,0,0,1,1\n", "--camera: eye needs three numbers", "--camera", "eye=0,1:target=0,0,0")
folder = os.path.join(OUT, "folder.csv")
os.makedirs(folder, exist_ok=True)
r, out = run_import(folder)
check(r.returncode != 0 and "folder.csv: cannot be read" in r.stderr and not os.path.exists(out), "refused a folder: " + r.stderr.strip())
# Control: the same file with the bad row removed imports.
with open(os.path.join(OUT, "ok.csv"), "w") as f:
    f.write("x,y,z,radius,density\n0,0,0,1,1\n1,1,1,1,1\n")
r, _ = run_import(os.path.join(OUT, "ok.csv"))
check(r.returncode == 0, "control: the well-formed file imports")
print("all import checks passed")

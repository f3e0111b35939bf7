#!/usr/bin/env python3
"""The artifact pictures of docs/metrics.md, made from bundled scenes.

    metric_pictures.py OUT_DIR            write ground-clip-clipping.png and
                                          flythrough-popping.png (docs/img)
    metric_pictures.py OUT_DIR --control  the same claims on a pair of
                                          methods where they must not hold

Each picture comes with the claim its caption makes, checked here on the
same pixels (the script fails when a claim does not hold):

  clipping  ground-clip at 256x256, a crop around planar's largest
            4-neighbour alpha jump: the jump beyond the reference's own
            jump there is > 0.5 for planar and < 0.2 for spherical (its
            largest is at a rim its quad misses, not at the ground).
  popping   flythrough at 128x128, t = 3.3 and 3.3 + 1/30 s: the pixels
            whose alpha changes by 0.05 more than the reference's own
            change are > 10x as many for planar as for spherical.

PNGs are written with zlib, colours by a small inferno table: nothing
beyond numpy and the sbv module is needed.
"""
import os
import struct
import sys
import zlib

import numpy as np
import sbv

# Inferno at 9 stops (matplotlib's table sampled at 0, 1/8, ..., 1).
_INFERNO = np.array([
    [0, 0, 4], [31, 12, 72], [85, 15, 109], [136, 34, 106], [186, 54, 85],
    [227, 89, 51], [249, 140, 10], [249, 201, 50], [252, 255, 164]], float)


def inferno(v):
    """v in [0, 1] -> uint8 RGB, piecewise linear between the stops."""
    x = np.clip(v, 0.0, 1.0) * (len(_INFERNO) - 1)
    i = np.minimum(x.astype(int), len(_INFERNO) - 2)
    f = (x - i)[..., None]
    return (_INFERNO[i] * (1 - f) + _INFERNO[i + 1] * f).round().astype(np.uint8)


def grey(v):
    g = (np.clip(v, 0.0, 1.0) * 255).round().astype(np.uint8)
    return np.stack([g, g, g], axis=-1)


def write_png(path, rgb):
    """An 8-bit RGB PNG; rows are image rows top to bottom."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(png)
    os.replace(tmp, path)


def upscale(rgb, k):
    return np.repeat(np.repeat(rgb, k, axis=0), k, axis=1)


def stack(panels, axis, gap=4):
    """Panels side by side (axis 1) or one above another (axis 0), white gaps."""
    shape = list(panels[0].shape)
    shape[axis] = gap
    out = []
    for p in panels:
        out += [p, np.full(shape, 255, np.uint8)]
    return np.concatenate(out[:-1], axis=axis)


def row(panels):
    return stack(panels, 1)


def column(rows):
    return stack(rows, 0)


def jumps(a):
    """Per pixel, the larger alpha difference to its right and lower neighbours."""
    return np.maximum(np.pad(np.abs(np.diff(a, axis=0)), ((0, 1), (0, 0))),
                      np.pad(np.abs(np.diff(a, axis=1)), ((0, 0), (0, 1))))


def clipping(out, sharp, smooth):
    scene = sbv.load(sbv.bundled_scene("ground-clip"))
    size = (256, 256)
    ref = sbv.reference(scene, size=size)["A"]
    a = {m: sbv.render(scene, method=m, size=size)["A"] for m in (sharp, smooth)}
    jump = jumps(a[sharp])
    y, x = np.unravel_index(int(jump.argmax()), jump.shape)
    h, w = 40, 72
    y0 = int(min(max(y - h // 2, 0), size[1] - h))
    x0 = int(min(max(x - w // 2, 0), size[0] - w))
    crop = (slice(y0, y0 + h), slice(x0, x0 + w))
    # The clipping score's idea: the jump beyond the reference's own jump there.
    excess = {m: float(np.maximum(jumps(a[m]) - jumps(ref), 0.0)[crop].max()) for m in (sharp, smooth)}
    write_png(os.path.join(out, "ground-clip-clipping.png"),
              row([upscale(grey(img[crop]), 3) for img in (ref, a[sharp], a[smooth])]))
    print("clipping: crop x %d..%d, y %d..%d; largest alpha jump beyond the reference's: %s" % (
        x0, x0 + w - 1, y0, y0 + h - 1, ", ".join("%s %.3f" % kv for kv in excess.items())))
    return excess[sharp] > 0.5 and excess[smooth] < 0.2


def popping(out, popper, steady):
    scene = sbv.load(sbv.bundled_scene("flythrough"))
    size = (128, 128)
    t0, t1 = 3.3, 3.3 + 1.0 / 30.0
    ref = [sbv.reference(scene, time=t, size=size)["A"] for t in (t0, t1)]
    d_ref = np.abs(ref[1] - ref[0])
    rows, counts = [], {}
    for m in (popper, steady):
        a = [sbv.render(scene, method=m, time=t, size=size)["A"] for t in (t0, t1)]
        excess = np.maximum(np.abs(a[1] - a[0]) - d_ref, 0.0)
        counts[m] = int((excess > 0.05).sum())
        rows.append(row([upscale(grey(a[0]), 2), upscale(grey(a[1]), 2), upscale(inferno(excess / 0.5), 2)]))
    write_png(os.path.join(out, "flythrough-popping.png"), column(rows))
    print("popping: t = %.4f -> %.4f; pixels changing 0.05 beyond the reference: %s" % (
        t0, t1, ", ".join("%s %d" % kv for kv in counts.items())))
    return counts[popper] > 10 * max(counts[steady], 1)


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = argv[1]
    control = "--control" in argv[2:]
    os.makedirs(out, exist_ok=True)
    # The control asks the same of spherical-exact, which has neither artifact.
    sharp = "spherical-exact" if control else "planar"
    ok = {"clipping": clipping(out, sharp, "spherical"), "popping": popping(out, sharp, "spherical")}
    for name, held in ok.items():
        print("%s: the caption's claim %s" % (name, "holds" if held else "does NOT hold"))
    return 0 if all(ok.values()) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/env python3
"""Checks glTF files against the SBV_particles extension's JSON Schema:
check_scenes.py FILE.gltf...

Every primitive's extensions.SBV_particles must conform; a file that has
such primitives must list SBV_particles in extensionsUsed and not in
extensionsRequired. Negative controls (objects the schema must refuse)
run first, so a schema that accepts everything fails here."""
import json
import os
import sys

try:
    import jsonschema
except ImportError:
    sys.exit("python3-jsonschema is missing (the README's test command installs it)")

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMA = os.path.join(HERE, "schema", "mesh.primitive.SBV_particles.schema.json")


def main():
    validator = jsonschema.Draft7Validator(json.load(open(SCHEMA)))
    for bad in [{}, {"kind": "plasma"}, {"kind": "smoke", "g": 1.0}, {"kind": "fire", "detail": {"image": 0}},
                {"kind": "dust", "detail": {"image": -1, "frames": 2}}, {"kind": "smoke", "colour": 1}]:
        if validator.is_valid(bad):
            sys.exit(f"the schema accepts {json.dumps(bad)}, which it must refuse")
    errors = 0
    systems = 0
    for path in sys.argv[1:]:
        doc = json.load(open(path))
        found = False
        for m, mesh in enumerate(doc.get("meshes", [])):
            for p, prim in enumerate(mesh.get("primitives", [])):
                ext = prim.get("extensions", {}).get("SBV_particles")
                if ext is None:
                    continue
                found = True
                systems += 1
                where = f"/meshes/{m}/primitives/{p}/extensions/SBV_particles"
                for e in validator.iter_errors(ext):
                    print(f"{path}: {where}/{'/'.join(str(x) for x in e.absolute_path)}: {e.message[:300]}")
                    errors += 1
                if prim.get("mode") != 0:
                    print(f"{path}: /meshes/{m}/primitives/{p}/mode: SBV_particles needs POINTS (0)")
                    errors += 1
        if found and "SBV_particles" not in doc.get("extensionsUsed", []):
            print(f"{path}: /extensionsUsed: SBV_particles is not listed")
            errors += 1
        if "SBV_particles" in doc.get("extensionsRequired", []):
            print(f"{path}: /extensionsRequired: SBV_particles must not be required (other viewers still load the meshes)")
            errors += 1
    if errors:
        sys.exit(1)
    print(f"{systems} particle system(s) in {len(sys.argv) - 1} file(s) conform to {os.path.basename(SCHEMA)}")


main()

#!/usr/bin/env python3
"""Every example in the SBV_particles README is a file in examples/ that
sbv loads, and `sbv info` names its morph attributes as the file does.

Usage: check_examples.py SBV README.md [--control]
--control changes one value in the README's first block first: the run
then passes only if exactly that block is reported as differing."""
import json, os, re, subprocess, sys

sbv, readme = sys.argv[1], sys.argv[2]
control = "--control" in sys.argv[3:]
folder = os.path.dirname(os.path.abspath(readme))
text = open(readme, encoding="utf-8").read()
if control:
    text = text.replace('"kind": "smoke", "g": 0.3', '"kind": "smoke", "g": 0.4', 1)

# A link to examples/NAME.gltf, then the next ```json block: its file.
pairs = re.findall(r"\]\((examples/[^)]+\.gltf)\)[^`]*?```json\n(.*?)```", text, re.S)
failures = []
listed = {name for name, _ in pairs}
for name in sorted(os.listdir(os.path.join(folder, "examples"))):
    if "examples/" + name not in listed:
        failures.append(f"examples/{name}: not shown in the README")
for name, block in pairs:
    path = os.path.join(folder, name)
    if not os.path.exists(path):
        failures.append(f"{name}: the README shows it, but there is no such file")
        continue
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    if json.loads(block) != doc:
        failures.append(f"{name}: the README's block differs from the file")
    run = subprocess.run([sbv, "info", path, "--json"], capture_output=True, text=True)
    if run.returncode != 0:
        failures.append(f"{name}: sbv info failed: {run.stderr.strip()}")
        continue
    info = json.loads(run.stdout)
    for system in info["particle_systems"]:
        if "morph" not in system:
            continue
        used = set()
        for mesh in doc["meshes"]:
            for prim in mesh["primitives"]:
                for t in prim.get("targets", []):
                    used |= set(t)
        named = set(system["morph"]["attributes"])
        if named != used:
            failures.append(f"{name}: sbv info names {sorted(named)}, the file's targets hold {sorted(used)}")
print(f"{len(pairs)} examples checked")
for f in failures:
    print("FAIL", f)
if control:
    expected = ["examples/minimal.gltf: the README's block differs from the file"]
    print("control:", "caught" if failures == expected else "NOT caught")
    sys.exit(0 if failures == expected else 1)
sys.exit(1 if failures else 0)

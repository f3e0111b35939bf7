"""python.stubs: sbv.pyi names exactly what the module defines: its
functions, classes (with their public methods and attributes) and
attributes. With --drop NAME (the control) that name is taken out of the
stubs first, and the check must fail naming it.

Usage: test_stubs.py STUBS [--drop NAME]   (sbv importable)
"""
import ast
import sys

import sbv

stubs_file = sys.argv[1]
drop = sys.argv[3] if len(sys.argv) == 4 and sys.argv[2] == "--drop" else None
tree = ast.parse(open(stubs_file).read())
ALIASES = {"Json", "Size", "Camera", "Candidate"}  # the stubs' own type aliases


def names_in(body):
    out = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = node
    return out


stubbed = {k: v for k, v in names_in(tree.body).items() if k not in ALIASES}
if drop:
    stubbed.pop(drop, None)
module = {n for n in dir(sbv) if not n.startswith("_")} | {"__version__"}
problems = [f"not in the stubs: {n}" for n in sorted(module - set(stubbed))]
problems += [f"in the stubs but not the module: {n}" for n in sorted(set(stubbed) - module)]
for name, node in stubbed.items():
    if not isinstance(node, ast.ClassDef) or name not in module or name == "Error":
        continue
    cls = getattr(sbv, name)
    have = {n for n in dir(cls) if not n.startswith("_")}
    stub = {n for n in names_in(node.body) if not n.startswith("_")}
    problems += [f"not in the stubs: {name}.{n}" for n in sorted(have - stub)]
    problems += [f"in the stubs but not the module: {name}.{n}" for n in sorted(stub - have)]
print("\n".join(problems) or f"{len(stubbed)} names, as the module defines them")
sys.exit(1 if problems else 0)

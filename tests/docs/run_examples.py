"""docs.examples: every ```python block of the given Markdown files runs
(each in a fresh interpreter, in a scratch folder) and, where a ```text
block follows it, prints exactly that. A block preceded by a line
`<!-- illustrative ... -->` is not run (C++ fragments, a user's own
files). With --control the first expected output is altered, and the
run must fail saying so.

Usage: run_examples.py SCRATCH FILE.md... [--control]   (sbv importable)
"""
import subprocess
import sys
import tempfile
from pathlib import Path

from fences import fenced_blocks

args = [a for a in sys.argv[1:] if a != "--control"]
control = "--control" in sys.argv
scratch = Path(args[0])
scratch.mkdir(parents=True, exist_ok=True)
failures, ran, altered = [], 0, False
for md in args[1:]:
    blocks = fenced_blocks(md)
    for i, (lang, body, where, mark_line) in enumerate(blocks):
        if lang != "python" or mark_line.startswith("<!-- illustrative"):
            continue
        expected = blocks[i + 1][1] if i + 1 < len(blocks) and blocks[i + 1][0] == "text" else None
        if control and expected is not None and not altered:
            expected, altered = "(altered) " + expected, True
        with tempfile.TemporaryDirectory(dir=scratch) as cwd:
            r = subprocess.run([sys.executable, "-c", body], cwd=cwd, capture_output=True, text=True, timeout=600)
        ran += 1
        if r.returncode != 0:
            failures.append(f"{where}: the example failed:\n{r.stdout}{r.stderr}")
        elif expected is not None and r.stdout.rstrip() != expected.rstrip():
            failures.append(f"{where}: the example printed\n{r.stdout}but the text says\n{expected}")
        else:
            print(f"ok {where}")
if ran == 0:
    failures.append("no Python example found: nothing was checked")
if control and not altered:
    failures.append("the control found no expected output to alter")
print("\n".join(failures))
sys.exit(1 if failures else 0)

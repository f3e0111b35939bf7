"""docs.commands: every ```sh block of the given Markdown files is run,
or marked. A line just before the block may say
  <!-- illustrative: WHY -->   not run (a user's own file, a GPU, ...)
  <!-- runs in: TEST -->       run by that ctest (it must be one)
  <!-- exit N -->              run here, and must exit N (default 0).
A command shown in another block ("$ sbv ...", with its output) must
carry one of the first two marks. Blocks run with `sh -e` in a scratch folder holding links to the
source's scenes/, report/, docs/ and to the build as build/, in file
order, so that a block may use what an earlier one wrote. With
--control a block is run that must exit 0 but fails, and the check
must fail saying so.

Usage: run_commands.py SOURCE BUILD SCRATCH FILE.md... [--control]
"""
import re
import shutil
import subprocess
import sys
from pathlib import Path

from fences import fenced_blocks

COMMAND = re.compile(r"^(\$ |\.?/?build/validate/sbv |sbv [a-z])")
MARK = re.compile(r"^<!-- (illustrative: .+|runs in: (\S+)|exit (\d+)) -->$")

args = [a for a in sys.argv[1:] if a != "--control"]
control = "--control" in sys.argv
src, build, scratch = Path(args[0]).resolve(), Path(args[1]).resolve(), Path(args[2]).resolve()
shutil.rmtree(scratch, ignore_errors=True)
scratch.mkdir(parents=True)
for name in ("scenes", "report", "docs"):
    (scratch / name).symlink_to(src / name)
(scratch / "build").symlink_to(build)
tests = set(re.findall(r"add_test\(NAME ([\w.]+)", (src / "tests" / "CMakeLists.txt").read_text()))
failures, ran, marked = [], 0, 0
files = args[3:]
blocks = []
for md in files:
    for lang, body, where, mark_line in fenced_blocks(md):
        if lang == "sh":
            blocks.append((where, body, mark_line))
        elif COMMAND.match(body.lstrip()):
            # A command shown with its output: it cannot run here, so a
            # mark must say which test runs it or why none does.
            mark = MARK.match(mark_line)
            if not mark or mark.group(3):
                failures.append(f"{where}: a command in a ```{lang} block, neither marked illustrative nor 'runs in: TEST'")
            elif mark.group(2) and mark.group(2) not in tests:
                failures.append(f"{where}: marked as run by {mark.group(2)}, which is no ctest")
            else:
                marked += 1
if control:
    blocks.append(("(control)", "false\n", ""))
for where, body, mark_line in blocks:
    mark = MARK.match(mark_line)
    expect = 0
    if mark and mark.group(1).startswith("illustrative"):
        marked += 1
        continue
    if mark and mark.group(2):
        marked += 1
        if mark.group(2) not in tests:
            failures.append(f"{where}: marked as run by {mark.group(2)}, which is no ctest")
        continue
    if mark and mark.group(3):
        expect = int(mark.group(3))
    r = subprocess.run(["sh", "-e", "-c", body], cwd=scratch, capture_output=True, text=True, timeout=900)
    ran += 1
    if r.returncode != expect:
        failures.append(f"{where}: exit {r.returncode}, the text expects {expect}:\n{body}{r.stdout[-2000:]}{r.stderr[-2000:]}")
    else:
        print(f"ok {where}")
if ran == 0:
    failures.append("no block was run: nothing was checked")
print(f"{ran} blocks run, {marked} marked")
print("\n".join(failures))
sys.exit(1 if failures else 0)

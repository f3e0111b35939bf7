#!/usr/bin/env python3
"""Every citation of the design document resolves.

A citation is `docs/design.md` followed by a quoted section title,
("docs/design.md, "Error bounds"" in a comment, a string or the README; a
comment may wrap it over lines). Each title must be a `## ` heading of
DESIGN_DOC. A citation of the former design document outside the
repository (its capitalised file name, or its numbered sections) fails
too. Usage: check_citations.py DESIGN_DOC ROOT... (files or folders;
a folder's planted/ controls only when named).
"""
import pathlib
import re
import sys

CITATION = re.compile(r'docs/design\.md`?,?\s*`?\\?"([^"\\]+)\\?"')
OLD = re.compile(r'(?<![\w/])DESIGN(\.md| §)')
SUFFIXES = {".h", ".cpp", ".md", ".py", ".cmake", ".txt", ".js", ".sh"}


def joined(text):
    # A comment or string continued on the next line reads as one line.
    text = re.sub(r'"\s*\n\s*"', "", text)  # "..." "..." over two lines
    return re.sub(r"\s*\n\s*(//|#)?\s*", " ", text)


def main(argv):
    design = pathlib.Path(argv[1])
    titles = {m.group(1).strip() for m in re.finditer(r"^## (.+)$", design.read_text(), re.M)}
    files = []
    for root in map(pathlib.Path, argv[2:]):
        # A folder's planted negative controls are checked only when named.
        files += [root] if root.is_file() else [
            p for p in sorted(root.rglob("*")) if p.suffix in SUFFIXES and p.is_file() and "planted" not in p.relative_to(root).parts]
    broken, count = [], 0
    for f in files:
        if f.resolve() == design.resolve() or f.name == pathlib.Path(__file__).name:
            continue
        text = f.read_text(errors="replace")
        for m in CITATION.finditer(joined(text)):
            count += 1
            if m.group(1).strip() not in titles:
                broken.append(f'{f}: "{m.group(1)}" is not a section of {design}')
        # In code, a citation names its section.
        if f.suffix in {".h", ".cpp"}:
            for m in re.finditer(r'docs/design\.md(?!`?,?\s*`?\\?")', joined(text)):
                broken.append(f"{f}: cites docs/design.md without a section")
        for m in OLD.finditer(text):
            broken.append(f"{f}: cites {m.group(0)}, which is not in this repository (cite docs/design.md)")
    for b in broken:
        print(b)
    if broken:
        return 1
    if count == 0:
        print("no citation found: nothing was checked")
        return 1
    print(f"{count} citations, every one a section of {design}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

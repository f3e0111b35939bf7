"""The fenced blocks of a Markdown file, as the docs tests read them:
each block's language, body, "FILE:LINE" and the line just before it
(where a mark such as <!-- illustrative: ... --> goes)."""
import re
from pathlib import Path

FENCE = re.compile(r"^```([a-z]*)[^\n]*\n(.*?)^```\s*$", re.M | re.S)


def fenced_blocks(md):
    text = Path(md).read_text()
    out = []
    for m in FENCE.finditer(text):
        before = text[:m.start()].rstrip().splitlines()
        out.append((m.group(1), m.group(2), f"{md}:{text[:m.start()].count(chr(10)) + 1}", before[-1] if before else ""))
    return out

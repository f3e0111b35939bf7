#!/usr/bin/env python3
"""Exit 0 if two sbv results.json files report the same run, else 1 with
the first difference. Timings, the command line, the reference cache's
counters and shard bookkeeping are not compared; every other value is, exactly
(numbers as written, so merged figures must be bit-identical)."""
import json
import sys

VOLATILE = {"seconds", "render_seconds", "metric_seconds", "command_line", "run", "cache", "shard"}


def first_difference(a, b, path="") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        keys = (set(a) | set(b)) - VOLATILE
        for k in sorted(keys):
            if k not in a or k not in b:
                return f"{path}/{k}: only in {'the first' if k in a else 'the second'}"
            d = first_difference(a[k], b[k], f"{path}/{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items against {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}/{i}")
            if d:
                return d
        return None
    if type(a) is not type(b) or a != b:
        return f"{path}: {json.dumps(a)[:120]} against {json.dumps(b)[:120]}"
    return None


def main() -> int:
    if len(sys.argv) != 3:
        print("usage: same_results.py A/results.json B/results.json", file=sys.stderr)
        return 2
    a, b = (json.load(open(p)) for p in sys.argv[1:])
    d = first_difference(a, b)
    if d:
        print(f"differ at {d}")
        return 1
    print("same results")
    return 0


if __name__ == "__main__":
    sys.exit(main())

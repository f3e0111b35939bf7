#!/usr/bin/env python3
"""Validates JSON files against a JSON Schema: validate_json.py SCHEMA FILE...
Exit 1 naming each file, JSON pointer and message that does not conform."""
import json
import sys

try:
    import jsonschema
except ImportError:
    sys.exit("python3-jsonschema is missing (the README's test command installs it)")


def main():
    schema = json.load(open(sys.argv[1]))
    validator = jsonschema.Draft7Validator(schema)
    bad = 0
    for path in sys.argv[2:]:
        with open(path) as f:
            doc = json.load(f)
        for e in sorted(validator.iter_errors(doc), key=lambda e: list(e.absolute_path)):
            pointer = "/" + "/".join(str(p) for p in e.absolute_path)
            print(f"{path}: {pointer}: {e.message[:300]}")
            bad += 1
    if bad:
        sys.exit(1)
    print(f"{len(sys.argv) - 2} file(s) conform to {sys.argv[1]}")


main()

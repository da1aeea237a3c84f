#!/usr/bin/env python3
"""Validates model files against schema/mbkin-model.schema.json (JSON Schema draft 2020-12), so that
the schema editors read and the loader agree on the shipped models, and that the schema rejects what
the loader rejects in a few bad variants. Comments (// and /* */) are removed first, outside strings.

usage: check_schema.py SCHEMA MODEL.json ...   (exit 77, skipped, without python3-jsonschema)
"""
import copy
import json
import sys

try:
    import jsonschema
except ImportError:
    print("SKIPPED: python3-jsonschema is not installed: the schema is not checked")
    sys.exit(77)


def strip_comments(text):
    out, i, n, quoted = [], 0, len(text), False
    while i < n:
        c = text[i]
        if quoted:
            out.append(c)
            if c == "\\" and i + 1 < n:
                out.append(text[i + 1])
                i += 1
            elif c == '"':
                quoted = False
        elif c == '"':
            quoted = True
            out.append(c)
        elif text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            i = n if end < 0 else end + 2
            continue
        else:
            out.append(c)
        i += 1
    return "".join(out)


def main():
    schema = json.load(open(sys.argv[1]))
    validator = jsonschema.Draft202012Validator(schema)
    failed = 0
    first = None
    for path in sys.argv[2:]:
        model = json.loads(strip_comments(open(path).read()))
        errors = sorted(validator.iter_errors(model), key=lambda e: list(e.path))
        for e in errors[:5]:
            print(f"{path}: /{'/'.join(map(str, e.path))}: {e.message[:200]}")
        failed += bool(errors)
        print(f"{path}: {'INVALID' if errors else 'valid'}")
        first = first or model
    # bad variants of the first model that the loader refuses must be refused by the schema too
    bad = []
    m = copy.deepcopy(first); m["joints"][0]["type"] = "Revolut"; bad.append(("unknown joint type", m))
    m = copy.deepcopy(first); m["joints"][0]["hx"] = [0, 0, 1]; bad.append(("unknown field", m))
    m = copy.deepcopy(first); m["units"] = "mm"; bad.append(("units", m))
    m = copy.deepcopy(first); m["outputs"] = [{"name": "a,b", "type": "point", "body": "x", "point": [0, 0, 0]}]
    bad.append(("comma in an output's name", m))
    m = copy.deepcopy(first); m["outputs"] = [{"name": "a", "type": "angle", "joint": "j", "hi": [0, 0, 1]}]
    bad.append(("angle output with joint and vectors", m))
    m = copy.deepcopy(first); m["outputs"] = [{"name": "a", "type": "distance", "i": "x", "si": [0, 0, 0]}]
    bad.append(("distance output without j", m))
    m = copy.deepcopy(first); m["drivers"][0]["law"] = {"type": "input", "slot": -1}
    bad.append(("negative input slot", m))
    for what, m in bad:
        ok = validator.is_valid(m)
        print(f"bad variant ({what}): {'ACCEPTED' if ok else 'rejected'}")
        failed += ok
    print("schema check:", "passed" if failed == 0 else f"{failed} failure(s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

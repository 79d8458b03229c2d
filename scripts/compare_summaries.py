#!/usr/bin/env python3
"""Whether two runs' summary.json files hold the same results, bit for bit.

    /usr/bin/python3 scripts/compare_summaries.py REFERENCE.json NEW.json

Every value of REFERENCE must be in NEW and equal to it (numbers compared exactly, as parsed
from their shortest round-trip text), except what a run's wall clock and build decide:
`wall_seconds`, each stage's `wall_seconds`, the Stokes fluid's `wall_seconds_this_session` and
`build`. Keys that only NEW has (a later build's additions) are listed but do not count. Exit
status 0 when the results are the same, 1 when they differ (each difference printed), 2 for a
file that cannot be read. Used by scripts/slp_check_build.sh (docs/REPRODUCTION.md) to decide
whether a build may continue a study.
"""

import json
import sys

IGNORED_LEAVES = {"wall_seconds", "wall_seconds_this_session"}
IGNORED_TOP = {"build"}


def flatten(value, path=()):
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not path and k in IGNORED_TOP:
                continue
            out.update(flatten(v, path + (k,)))
        return out
    if isinstance(value, list):
        out = {}
        for i, v in enumerate(value):
            out.update(flatten(v, path + (str(i),)))
        if not value:
            out[path] = []
        return out
    if path and path[-1] in IGNORED_LEAVES:
        return {}
    return {path: value}


def load(name):
    try:
        with open(name, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        print(f"compare_summaries.py: {name}: {e}", file=sys.stderr)
        sys.exit(2)


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    ref, new = flatten(load(argv[1])), flatten(load(argv[2]))
    differ = []
    for key, v in ref.items():
        if key not in new:
            differ.append(f"{'/'.join(key)}: missing in {argv[2]}")
        elif type(new[key]) is not type(v) or new[key] != v:
            differ.append(f"{'/'.join(key)}: {v!r} in {argv[1]}, {new[key]!r} in {argv[2]}")
    added = sorted("/".join(k) for k in new if k not in ref)
    if added:
        print(f"keys only in {argv[2]} (not compared): {', '.join(added)}")
    if differ:
        print(f"{len(differ)} values differ:")
        for line in differ:
            print("  " + line)
        return 1
    print(f"same results: {len(ref)} values equal (wall times and build not compared)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

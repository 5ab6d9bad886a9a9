#!/usr/bin/python3
"""Compares two output folders of opo runs (opo sim, opo map, opo plan), e.g. before and after a
refactor: every file byte for byte, except that JSON files are compared without their timing keys
(wall-clock figures differ from run to run). Prints one line per file; exits 1 on a difference.

  scripts/compare_runs.py out/before out/after
"""
import json
import os
import sys

TIMING = {"planning_time_s", "wall_time_s", "ms_per_frame", "solve_time_s", "tracking_ms_per_frame",
          "load_and_cloud_ms_per_frame", "octomap_ms_per_frame", "objects_ms_per_frame", "total_s"}
SKIP = {"report.md", "timing.json", "config_used.yaml"}  # timings, or the version line


def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


def main(before, after):
    differ = 0
    for root, _, files in os.walk(before):
        for name in sorted(files):
            a = os.path.join(root, name)
            rel = os.path.relpath(a, before)
            b = os.path.join(after, rel)
            if name in SKIP:
                continue
            if not os.path.exists(b):
                print(f"{rel}: missing in {after}")
                differ += 1
                continue
            if name.endswith(".json"):
                ja, jb = strip(json.load(open(a))), strip(json.load(open(b)))
                if ja == jb:
                    print(f"{rel}: same (without timing keys)")
                    continue
                keys = sorted(set(ja) ^ set(jb)) if isinstance(ja, dict) else []
                changed = sorted(k for k in ja if k in jb and ja[k] != jb[k]) if isinstance(ja, dict) else []
                print(f"{rel}: DIFFERENT (keys only in one: {keys}; values differ: {changed})")
                differ += 1
            elif open(a, "rb").read() == open(b, "rb").read():
                print(f"{rel}: same")
            else:
                print(f"{rel}: DIFFERENT")
                differ += 1
    return 1 if differ else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))

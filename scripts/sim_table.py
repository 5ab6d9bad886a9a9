#!/usr/bin/python3
"""The table of docs/results.md from opo sim output folders (each run with --method both):
per scene and seed ours / orbit, and per scene the mean over its seeds with the ratio.

  scripts/sim_table.py out/results/*      # folders named <scene>_<seed>
"""
import json
import os
import sys
from collections import defaultdict

COLUMNS = [("size IoU", "mean_size_iou", 3), ("trans err m", "mean_trans_err_m", 3), ("rot err deg", "mean_rot_err_deg", 2),
           ("chassis path m", "chassis_path_length_m", 2), ("motion time s", "execution_time_s", 1),
           ("ATE m", "ate_rmse_m", 4), ("self-obs.", "self_observation_frame_rate", 3),
           ("fallbacks", "tracking_fallback_frames", 0)]


def fmt(v, digits):
    return f"{v:.{digits}f}" if digits else f"{v:.0f}"


def main(folders):
    runs = defaultdict(dict)  # scene -> seed -> (ours, orbit)
    for d in folders:
        name = os.path.basename(os.path.normpath(d))
        scene, _, seed = name.rpartition("_")
        try:
            ours = json.load(open(os.path.join(d, "opo", "metrics.json")))
            orbit = json.load(open(os.path.join(d, "orbit", "metrics.json")))
        except OSError as e:
            sys.exit(f"sim_table: {d}: {e}")
        runs[scene][seed] = (ours, orbit)
    head = "| scene, seed | " + " | ".join(c[0] for c in COLUMNS) + " |"
    print(head)
    print("|" + "---|" * (len(COLUMNS) + 1))
    for scene in sorted(runs):
        for seed in sorted(runs[scene]):
            ours, orbit = runs[scene][seed]
            cells = [f"{fmt(ours[k], n)} / {fmt(orbit[k], n)}" for _, k, n in COLUMNS]
            print(f"| {scene}, {seed} | " + " | ".join(cells) + " |")
    for scene in sorted(runs):
        seeds = runs[scene].values()
        cells = []
        for _, k, n in COLUMNS:
            a = sum(r[0][k] for r in seeds) / len(seeds)
            b = sum(r[1][k] for r in seeds) / len(seeds)
            ratio = f" ({a / b:.2f})" if b else ""
            cells.append(f"{fmt(a, n if n else 1)} / {fmt(b, n if n else 1)}{ratio}")
        print(f"| **{scene}, mean of {len(seeds)}** | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])

#!/usr/bin/python3
"""Puts an `opo eval` batch's summary into docs/results.md.

Usage: scripts/update_results.py BATCH_DIR [--wall-time TEXT]

Replaces the text between the markers `<!-- opo eval: begin -->` and `<!-- opo eval: end -->`
with BATCH_DIR/summary.md (headings moved two levels down, the figure copied to
docs/eval_summary.png) and, when given, the batch's measured wall time. Refuses a batch that is
not at the full fidelity or that has runs not run.
"""
import json
import pathlib
import re
import shutil
import sys

BEGIN, END = "<!-- opo eval: begin -->", "<!-- opo eval: end -->"


def main(argv):
    if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != "--wall-time"):
        sys.exit(__doc__)
    batch = pathlib.Path(argv[1])
    root = pathlib.Path(__file__).resolve().parent.parent
    results = root / "docs" / "results.md"
    summary = json.loads((batch / "summary.json").read_text())
    if summary["fidelity"] != "full":
        sys.exit(f"{batch}: fidelity {summary['fidelity']}: docs/results.md takes the full preset only")
    if summary["missing"]:
        sys.exit(f"{batch}: {len(summary['missing'])} runs not run; finish the batch first")
    md = (batch / "summary.md").read_text()
    md = re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + 2) + " ", md, flags=re.M)
    md = md.replace("](summary.png)", "](eval_summary.png)")
    if len(argv) == 4:
        md = md.replace("```\n\n", f"```\n\nWall time of the batch on this 2-core machine: {argv[3]}.\n\n", 1)
    shutil.copyfile(batch / "summary.png", root / "docs" / "eval_summary.png")
    text = results.read_text()
    if BEGIN not in text or END not in text:
        sys.exit(f"{results}: the markers {BEGIN} and {END} are missing")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    results.write_text(head + BEGIN + "\n" + md.strip() + "\n" + END + tail)
    print(f"updated {results} and docs/eval_summary.png from {batch}")


if __name__ == "__main__":
    main(sys.argv)

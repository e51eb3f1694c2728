"""The Snakemake run of a sweep and `dragnet sweep` must produce the same run artefacts.
Usage: python3 compare_sweeps.py SNAKEMAKE_OUT STUDY_CSV"""
import csv
import json
import sys
from pathlib import Path

sm = Path(sys.argv[1])
study = list(csv.DictReader(open(sys.argv[2])))
by_label = {row["label"]: row["run"] for row in study}
seen = 0
for d in sorted(p for p in sm.iterdir() if p.is_dir()):
    run = json.loads((d / "traverse.json").read_text())["artifact"]
    analyze = json.loads((d / "analyze.json").read_text())
    if by_label.get(d.name) != run:
        print(f"FAIL: {d.name}: snakemake run {run} != dragnet sweep {by_label.get(d.name)}")
        sys.exit(1)
    if analyze["fd_total"]["mean"] is None:
        print(f"FAIL: {d.name}: no drag")
        sys.exit(1)
    seen += 1
if seen != len(study):
    print(f"FAIL: snakemake ran {seen} points, dragnet sweep {len(study)}")
    sys.exit(1)
print(f"ok: {seen} points, identical run artefacts from Snakemake and dragnet sweep")

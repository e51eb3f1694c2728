# Drag against the intruder's travel (not time) over the approach and the ROI's first 40 mm,
# for several V0 and seeds (issue 13 item 2): does the transient end at the same distance?
import sys, pyarrow.parquet as pq
bins = [(0, 20), (20, 40), (40, 60), (60, 80), (80, 100), (100, 120)]
for label, path in zip(sys.argv[1::2], sys.argv[2::2]):
    d = pq.read_table(path).to_pydict()
    x0 = d['x_intruder'][0]
    s = [(x - x0) * 1e3 for x in d['x_intruder']]
    f = d['fd_total_mean']
    row = []
    for lo, hi in bins:
        v = [fi for si, fi in zip(s, f) if lo < si <= hi]
        row.append(sum(v) / len(v) if v else float('nan'))
    roi = [fi for si, fi in zip(s, f) if 80 < si <= 120]
    print(f"{label:14s} " + " ".join(f"{x:.3f}" for x in row) + f" | ROI first 40 mm {sum(roi)/len(roi):.3f}")

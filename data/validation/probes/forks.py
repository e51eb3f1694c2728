"""Paired forks: the step's effect on the drag and the ROI fabric from a common state.

Reads the outputs of the fork experiment (data/validation/README.md, "The step's effect from
a common state"): for each start time t0, one `traverse --from <checkpoint at t0>` per step
(`ref` = Δt_ref, `x4`, `x8`), each running TAU seconds, and its `analyze` tables in
`ana-<t0>-<name>/`. Prints, per variant against `ref`, the mean paired difference of
⟨F_D,total⟩ (relative to the ref mean over all forks), of ROI ⟨Z⟩ and of ROI ⟨ρ⟩ (all,
bearing, dissipative), with the standard error from the scatter of the per-fork differences
(forks start 1 or more seconds apart; the drag decorrelates within about a second, which the
noise floor below and the correlation of neighbouring forks' differences check). The state at t0 itself (the same in
every variant) is left out of the fabric means. Also the drag difference by 0.5 s sub-window
after the fork, which says how fast the step's effect sets in.

usage: python forks.py DIR [DIR ...]

Several DIRs (forks from different base runs, `forks.sh` with BASE_KEY) are pooled: every
complete start time of every DIR is one sample; the per-DIR figures are printed as well.
"""

import math
import os
import sys

import pyarrow.parquet as pq

DIRS = sys.argv[1:]
VARIANTS = ["ref", "x4", "x8"]


def mean(xs):
    return sum(xs) / len(xs)


def se(xs):
    m = mean(xs)
    if len(xs) < 2:
        return float("nan")
    return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1) / len(xs))


def fork(DIR, t0, name):
    ana = os.path.join(DIR, f"ana-{t0}-{name}")
    if not os.path.exists(os.path.join(DIR, f"fork-{t0}-{name}.ana.json")):
        return None
    drag = pq.read_table(os.path.join(ana, "drag.parquet")).to_pylist()
    t0f = float(t0)
    rows = [r for r in drag if r["t"] > t0f + 1e-9]
    out = {"fd": mean([r["fd_total"] for r in rows])}
    for k in range(4):
        sub = [r["fd_total"] for r in rows if t0f + 0.5 * k < r["t"] <= t0f + 0.5 * (k + 1) + 1e-9]
        out[f"fd{k}"] = mean(sub)
    frames = pq.read_table(os.path.join(ana, "frames.parquet")).to_pylist()
    out["cavity"] = mean([1e6 * r["cavity_area_small"] for r in frames if r["t"] > t0f + 1e-9])
    fabric = pq.read_table(os.path.join(ana, "fabric.parquet")).to_pylist()
    for net in ["all", "bearing", "dissipative"]:
        fr = [r for r in fabric if r["region"] == "roi" and r["network"] == net and r["t"] > t0f + 1e-9]
        out[f"z_{net}"] = mean([r["z"] for r in fr])
        out[f"rho_{net}"] = mean([r["rho"] for r in fr])
    return out


# Samples keyed (DIR, t0), in DIR order then time order.
data = {}
for DIR in DIRS:
    starts = sorted({f.split("-")[1] for f in os.listdir(DIR) if f.startswith("fork-") and f.endswith(".ana.json")}, key=float)
    for t0 in starts:
        d = {v: fork(DIR, t0, v) for v in VARIANTS}
        # A batch may run without x4 (`VARIANTS="ref x8" forks.sh …`): each comparison uses
        # the start times that have both of its forks.
        if d["ref"] and d["x8"]:
            data[(DIR, t0)] = d
for DIR in DIRS:
    ts = [t0 for (dd, t0) in data if dd == DIR]
    print(f"{DIR}: {len(ts)} complete start times: {', '.join(ts)}")
print(f"{len(data)} complete start times in all")
ref_fd = mean([d["ref"]["fd"] for d in data.values()])
print(f"ref: <F_D,total> = {ref_fd:.4f} N over all forks")
# Per variant, the start times that have its fork.
by_variant = {v: {key: d for key, d in data.items() if d[v]} for v in VARIANTS[1:]}


def dfd_of(d, v):
    """A fork's paired drag difference, in % of the ref forks' mean."""
    return 100 * (d[v]["fd"] - d["ref"]["fd"]) / ref_fd


for v, vdata in by_variant.items():
    dfd = [dfd_of(d, v) for d in vdata.values()]
    line = f"{v}: dF_D {mean(dfd):+.2f} +- {se(dfd):.2f} %"
    # Forks 1 s apart overlap for 1 s of their 2; the means of groups of start times in the
    # same 3 s (whole seconds 3k, 3k+1, 3k+2 of one DIR) are independent, whatever the
    # correlation within a group.
    groups = {}
    for (dd, t0), d in vdata.items():
        groups.setdefault((dd, int(round(float(t0))) // 3), []).append(dfd_of(d, v))
    gm = [mean(xs) for xs in groups.values()]
    gw = [len(xs) for xs in groups.values()]
    wm = sum(m * w for m, w in zip(gm, gw)) / sum(gw)
    gse = math.sqrt(sum(w * w * (m - wm) ** 2 for m, w in zip(gm, gw)) / sum(gw) ** 2 * len(gm) / (len(gm) - 1))
    line += f" (+- {gse:.2f} % from {len(gm)} groups of 3 s)"
    if len(DIRS) > 1:
        for DIR in DIRS:
            xs = [dfd_of(d, v) for (dd, _), d in vdata.items() if dd == DIR]
            if xs:
                line += f" [{DIR}: {mean(xs):+.2f} +- {se(xs):.2f} % over {len(xs)}]"
    for key in ["z_all", "rho_all", "z_bearing", "rho_bearing", "z_dissipative", "rho_dissipative"]:
        if key.startswith("z"):
            dx = [100 * (d[v][key] - d["ref"][key]) / d["ref"][key] for d in vdata.values()]
            line += f"; d{key} {mean(dx):+.2f} +- {se(dx):.2f} %"
        else:
            dx = [d[v][key] - d["ref"][key] for d in vdata.values()]
            line += f"; d{key} {mean(dx):+.4f} +- {se(dx):.4f}"
    dc = [100 * (d[v]["cavity"] - d["ref"]["cavity"]) / d["ref"]["cavity"] for d in vdata.values()]
    line += f"; dcavity {mean(dc):+.1f} +- {se(dc):.1f} %"
    print(line)
    subs = []
    for k in range(4):
        dk = [100 * (d[v][f"fd{k}"] - d["ref"][f"fd{k}"]) / ref_fd for d in vdata.values()]
        subs.append(f"{0.5 * k:.1f}-{0.5 * (k + 1):.1f} s: {mean(dk):+.2f} +- {se(dk):.2f} %")
    print("   by time after the fork: " + "; ".join(subs))
# Are forks that start 1 s apart independent samples (what the standard errors above assume)?
# The correlation of their paired drag differences says.
for v, vdata in by_variant.items():
    keys = list(vdata)
    pairs = [(vdata[a][v]["fd"] - vdata[a]["ref"]["fd"], vdata[b][v]["fd"] - vdata[b]["ref"]["fd"])
             for a, b in zip(keys, keys[1:]) if a[0] == b[0] and abs(float(b[1]) - float(a[1]) - 1.0) < 0.01]
    if len(pairs) >= 3:
        xs, ys = [p[0] for p in pairs], [p[1] for p in pairs]
        mx, my = mean(xs), mean(ys)
        c = sum((x - mx) * (y - my) for x, y in pairs)
        r = c / math.sqrt(sum((x - mx) ** 2 for x in xs) * sum((y - my) ** 2 for y in ys))
        print(f"{v}: correlation of the drag differences of forks 1 s apart: {r:+.2f} over {len(pairs)} pairs")
# The noise floor of the pairing: the x8 fork against the base run itself over the same
# window. They start from the same state with the same step and differ only by the rounding
# of the continued clock (t0 + k dt against (k0 + k) dt), so what separates them is chaos.
base_dir = os.path.join(DIRS[0], "ana-base")
if os.path.exists(os.path.join(base_dir, "drag.parquet")):
    bdrag = pq.read_table(os.path.join(base_dir, "drag.parquet")).to_pylist()
    bfab = [r for r in pq.read_table(os.path.join(base_dir, "fabric.parquet")).to_pylist() if r["region"] == "roi"]
    diffs, dz, drho = [], [], []
    subs = [[] for _ in range(4)]
    for (dd, t0), d in data.items():
        if dd != DIRS[0]:
            continue
        a = float(t0)
        rows = [r for r in bdrag if a + 1e-9 < r["t"] <= a + 2.0 + 1e-6]
        diffs.append(100 * (d["x8"]["fd"] - mean([r["fd_total"] for r in rows])) / ref_fd)
        for k in range(4):
            sub = [r["fd_total"] for r in rows if a + 0.5 * k < r["t"] <= a + 0.5 * (k + 1) + 1e-9]
            subs[k].append(100 * (d["x8"][f"fd{k}"] - mean(sub)) / ref_fd)
        fr = [r for r in bfab if r["network"] == "all" and a + 1e-9 < r["t"] <= a + 2.0 + 1e-6]
        dz.append(100 * (d["x8"]["z_all"] - mean([r["z"] for r in fr])) / d["x8"]["z_all"])
        drho.append(d["x8"]["rho_all"] - mean([r["rho"] for r in fr]))
    print(f"x8 fork - base run (noise floor): dF_D {mean(diffs):+.2f} +- {se(diffs):.2f} % "
          f"(one fork's |d| rms {math.sqrt(mean([x * x for x in diffs])):.2f} %); "
          f"dZ {mean(dz):+.2f} +- {se(dz):.2f} %; drho {mean(drho):+.4f} +- {se(drho):.4f}")
    print("   by time after the fork: " + "; ".join(
        f"{0.5 * k:.1f}-{0.5 * (k + 1):.1f} s: rms {math.sqrt(mean([x * x for x in subs[k]])):.2f} %" for k in range(4)))
# How much the pairing helps: the scatter of the ref forks' own means against that of the differences.
fds = [d["ref"]["fd"] for d in data.values()]
print(f"scatter of the ref forks' means: {100 * se(fds) * math.sqrt(len(fds)) / ref_fd:.1f} % (one fork), "
      f"of x8 - ref: {se([100 * (d['x8']['fd'] - d['ref']['fd']) / ref_fd for d in data.values()]) * math.sqrt(len(fds)):.1f} %")
for (dd, t0), d in data.items():
    x4 = d["x4"] or {"fd": math.nan, "rho_all": math.nan}
    print(f"  {dd} t0 = {float(t0):7.3f} s: ref {d['ref']['fd']:.4f}, x4 {x4['fd']:.4f}, x8 {d['x8']['fd']:.4f} N; "
          f"ROI rho all {d['ref']['rho_all']:.3f} {x4['rho_all']:.3f} {d['x8']['rho_all']:.3f}")

#!/usr/bin/env bash
# Cross-code check: dragnet and Debian's LIGGGHTS 3.8, an independent implementation of the
# same contact law and integrator, on the same grains (data/scenes/gas.toml: 175 grains
# colliding with each other, the walls and the moving intruder under the paper's contact laws,
# friction included; no basal friction, which LIGGGHTS lacks). Both codes store every grain
# every 10 steps for 5 000 steps; the check compares positions, full-step velocities, spins
# and the force on the intruder, and fails if any position differs by more than TOL_X metres
# (default 1e-12) or a kind of contact never occurs. DECISIONS.md D36 says what it covers.
# Usage: bash pipeline/check-vs-liggghts.sh        (DRAGNET_BIN=path checks that binary)
# Installs liggghts and openmpi-bin with apt if they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
source pipeline/liggghts/prepare.sh
store=$work/store
# The scene's step, intruder speed, snapshot cadence and wall half-widths, for LIGGGHTS's deck
# and the comparison (one source: the scene file).
read -r dt v0 every hx hy <<< "$(python3 -c '
import sys, tomllib
s = tomllib.load(open(sys.argv[1], "rb"))
dt = s["integration"]["dt"]
print(dt, s["traverse"]["v0"], round(s["traverse"]["snapshot_interval"] / dt), s["cell"]["lx"] / 2, s["cell"]["ly"] / 2)' data/scenes/gas.toml)"
"$bin" traverse data/scenes/gas.toml --store "$store" --json > "$work/run.json"
run=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["artifact"])' "$work/run.json")
"$bin" show "$run" --store "$store" --json > "$work/show.json"
read -r pack steps <<< "$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["packing"], d["steps"])' "$work/show.json")"
"$bin" export "$pack" --format liggghts --out "$work/gas.data" --store "$store" > /dev/null
mkdir "$work/dragnet" "$work/liggghts"
python3 -c 'import json,sys; [print(s["step"], s["object"]) for s in json.load(open(sys.argv[1]))["stored_states"]]' "$work/show.json" \
  | while read -r step object; do
      "$bin" export "$object" --format csv --out "$work/dragnet/$step.csv" --store "$store" > /dev/null
    done
deck=$(pwd)/pipeline/liggghts/check.in
(cd "$work/liggghts" && liggghts -var data ../gas.data -var nrun "$steps" -var every "$every" -var dt "$dt" \
  -var v0 "$v0" -var hx "$hx" -var hy "$hy" -in "$deck" -log none > liggghts.out 2>&1) \
  || { cat "$work/liggghts/liggghts.out"; exit 1; }
python3 - "$work" "${TOL_X:-1e-12}" "$dt" "$hx" "$hy" <<'PY'
import csv, glob, math, os, sys
work, tol, dt, hx, hy = sys.argv[1], *map(float, sys.argv[2:])
def liggghts(step):
    text = open(f"{work}/liggghts/dump.{step}.txt").read()
    rows = text.split("ITEM: ATOMS")[1].strip().split("\n")[1:]
    out = {}
    for r in rows:
        f = r.split()
        out[int(f[0]) - 1] = dict(zip("type mass radius x y vx vy omega fx fy".split(), map(float, f[1:])))
    return out
def dragnet(step):
    return {int(r["id"]): {k: float(v) for k, v in r.items() if k != "id"}
            for r in csv.DictReader(open(f"{work}/dragnet/{step}.csv"))}
steps = sorted(int(os.path.basename(p)[:-4]) for p in glob.glob(f"{work}/dragnet/*.csv"))
worst_x = worst_v = worst_w = worst_f = 0.0
same_x = total_x = 0
contacts = {"grain-grain": 0, "grain-wall": 0, "grain-intruder": 0}
first_off = None
for step in steps:
    lig, dra = liggghts(step), dragnet(step)
    intruder = max(lig)  # the last atom
    assert len(dra) == intruder, f"{len(dra)} grains in dragnet, {intruder} in LIGGGHTS"
    step_x = 0.0
    for g, d in dra.items():
        l = lig[g]
        for a in ("x", "y"):
            total_x += 1
            same_x += l[a] == d[a]
            step_x = max(step_x, abs(l[a] - d[a]))
        # dragnet stores the half-step v^{n-1/2}; LIGGGHTS's dump holds v^n = v^{n-1/2} + (dt/2) F^n/m.
        if step > 0:
            for a, f in (("vx", "fx"), ("vy", "fy")):
                vn = d[a] + 0.5 * dt / l["mass"] * d[f]
                worst_v = max(worst_v, abs(vn - l[a]) / max(abs(l[a]), 1e-3))
            # The same for the spin, with a disk's moment of inertia (LIGGGHTS's in 2D too).
            wn = d["omega"] + 0.5 * dt * d["torque"] / (0.5 * l["mass"] * l["radius"] ** 2)
            worst_w = max(worst_w, abs(wn - l["omega"]) / max(abs(l["omega"]), 1.0))
    worst_x = max(worst_x, step_x)
    if step_x > tol and first_off is None:
        first_off = step
    if step > 0:
        fd = (sum(d["fdx"] for d in dra.values()), sum(d["fdy"] for d in dra.values()))
        fl = (lig[intruder]["fx"], lig[intruder]["fy"])
        worst_f = max(worst_f, math.hypot(fd[0] - fl[0], fd[1] - fl[1]))
    # Contacts of this state, from the positions (LIGGGHTS's), by kind.
    pts = [(l["x"], l["y"], l["radius"]) for g, l in sorted(lig.items()) if g < intruder]
    xi, yi = lig[intruder]["x"], lig[intruder]["y"]
    for i, (x, y, r) in enumerate(pts):
        contacts["grain-intruder"] += math.hypot(x - xi, y - yi) < r + lig[intruder]["radius"]
        contacts["grain-wall"] += (abs(x) > hx - r) + (abs(y) > hy - r)
        for x2, y2, r2 in pts[i + 1:]:
            contacts["grain-grain"] += math.hypot(x - x2, y - y2) < r + r2
print(f"{len(steps)} stored states of {len(dra)} grains, steps 0 to {steps[-1]}, dt = {dt} s")
print(f"contacts seen in those states: " + ", ".join(f"{k} {v}" for k, v in contacts.items()))
print(f"positions: {same_x} of {total_x} coordinates bit for bit equal; largest difference {worst_x:.3e} m")
print(f"full-step velocities and spins: largest relative differences {worst_v:.3e} and {worst_w:.3e}")
print(f"force on the intruder: largest difference {worst_f:.3e} N")
if first_off is not None:
    print(f"FAIL: positions differ by more than {tol:g} m from step {first_off}")
    sys.exit(1)
if min(contacts.values()) == 0:
    print("FAIL: a kind of contact never occurred, so the check did not test it")
    sys.exit(1)
print(f"pass: every position within {tol:g} m of LIGGGHTS's")
PY

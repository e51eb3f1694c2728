#!/usr/bin/env bash
# Side-by-side benchmark: dragnet and Debian's LIGGGHTS 3.8 on the same packing (the paper's
# φ = 0.76 scene, exported from dragnet), the same number of steps, 1 and 2 threads/ranks.
# Usage: [ROUNDS=3] bash pipeline/bench-vs-liggghts.sh [STEPS]   (default 5000; on an idle machine)
# dragnet runs twice a round: as the scene is (its energy ledger booked) and with
# integration.energy_ledger=false, the same dynamics without the ledger (LIGGGHTS books none).
# Installs liggghts and openmpi-bin with apt if they are missing. DRAGNET_BIN=path benches that
# dragnet binary instead of building this checkout's (to set two commits side by side).
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-5000}
store=${DRAGNET_STORE:-dragnet-store}
source pipeline/liggghts/prepare.sh
pack=$("$bin" pack data/scenes/paper.toml --store "$store" --json 2> /dev/null \
  | python3 -c 'import json,sys; print(json.load(sys.stdin)["artifact"])')
"$bin" export "$pack" --format liggghts --out "$work/pack.data" --store "$store" > /dev/null
cp pipeline/liggghts/bench.in "$work/"
rounds=${ROUNDS:-3}
load=$(cut -d' ' -f1-3 /proc/loadavg)
# The codes alternate round by round, so that a change of the machine's speed (this VM's moved
# by 40 % within minutes) falls on both; the medians and the fastest rounds are reported.
for r in $(seq "$rounds"); do
  (cd "$work" && stdbuf -o0 liggghts -var data pack.data -var nrun "$steps" -in bench.in -log none > "l1-$r.out" 2>&1)
  (cd "$work" && mpirun -np 2 stdbuf -o0 liggghts -var data pack.data -var nrun "$steps" -in bench.in -log none > "l2-$r.out" 2>&1)
  "$bin" bench data/scenes/paper.toml --store "$store" --steps "$steps" --warmup 500 --threads 1,2 --json \
    > "$work/dragnet-$r.json" 2> /dev/null
  "$bin" bench data/scenes/paper.toml --store "$store" --steps "$steps" --warmup 500 --threads 1,2 --json \
    --set integration.energy_ledger=false > "$work/dragnet-off-$r.json" 2> /dev/null
done
python3 - "$work" "$steps" "$rounds" "$load" <<'PY'
import json, re, statistics, sys
work, steps, rounds, load = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
def liggghts(f):
    out = open(f"{work}/{f}").read()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    loop, atoms = float(m.group(1)), int(m.group(4))
    z = re.findall(r"^\s+\d+\s+\d+\s+\S+\s+(\S+)\s+\S+\s*$", out, re.M)
    return loop / (int(m.group(3)) * (atoms - 1)) * 1e9, z[-1] if z else "?"
lig = {c: [liggghts(f"l{c}-{r}.out")[0] for r in range(1, rounds + 1)] for c in (1, 2)}
z_lig = liggghts("l1-1.out")[1]
runs = [json.load(open(f"{work}/dragnet-{r}.json")) for r in range(1, rounds + 1)]
dr = [{x["threads"]: x for x in run["results"]} for run in runs]
lanes = runs[0].get("lanes", "portable (before the lane choice)")
dra = {c: [d[c]["ns_per_particle_step"] for d in dr] for c in (1, 2)}
off = [{x["threads"]: x for x in json.load(open(f"{work}/dragnet-off-{r}.json"))["results"]}
       for r in range(1, rounds + 1)]
assert all(o[c]["final_state"] == d[c]["final_state"] for o, d in zip(off, dr) for c in (1, 2)), \
    "the run without the ledger must end in the same state"
dra_off = {c: [o[c]["ns_per_particle_step"] for o in off] for c in (1, 2)}
med = lambda v: statistics.median(v)
print(f"same packing, {steps} steps, {rounds} alternating rounds, load average before {load};")
print(f"dragnet's contact lanes: {lanes}")
print("ns per particle-step, median (fastest round):")
print(f"  {'':8} {'dragnet':>15} {'LIGGGHTS':>15} {'ratio':>6}")
for c, name in ((1, "1 core"), (2, "2 cores")):
    print(f"  {name:8} {med(dra[c]):7.1f} ({min(dra[c]):5.1f}) {med(lig[c]):7.1f} ({min(lig[c]):5.1f}) "
          f"{med(lig[c]) / med(dra[c]):5.1f}x")
for c, name in ((1, "1 core"), (2, "2 cores")):
    print(f"  {name:8} {med(dra_off[c]):7.1f} ({min(dra_off[c]):5.1f}) {'':15} "
          f"{med(lig[c]) / med(dra_off[c]):5.1f}x  dragnet without the energy ledger")
print(f"  every round: dragnet 1 core {' '.join('%.0f' % x for x in dra[1])}, 2 cores "
      f"{' '.join('%.0f' % x for x in dra[2])}; LIGGGHTS {' '.join('%.0f' % x for x in lig[1])}, "
      f"{' '.join('%.0f' % x for x in lig[2])}")
print(f"  speed-up 1 -> 2 (medians): dragnet {med(dra[1]) / med(dra[2]):.2f}x, "
      f"LIGGGHTS {med(lig[1]) / med(lig[2]):.2f}x; Z: dragnet {dr[0][1]['z']:.2f}, LIGGGHTS {z_lig}")
PY

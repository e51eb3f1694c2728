#!/usr/bin/env bash
# Paired forks over the ROI window (data/validation/README.md, "The step's effect from a common
# state"): continue one 8 Δt_ref run from its checkpoints at three steps each, 2 s per fork,
# two forks at a time on one thread each, then `analyze` each; `forks.py OUT` compares them.
#
# usage: DRAGNET=target/release/dragnet STORE=/path/store OUT=/path/forks \
#          bash data/validation/probes/forks.sh [FIRST STEP LAST]   (checkpoint indices, default 30 3 84)
# Run from the repository root. The base run is made first (cached if it is in the store):
#   dragnet traverse data/scenes/paper.toml --set integration.dt=2.56e-5 --set traverse.distance=0.240
# Its checkpoints are 1.00096 s apart (39 100 steps of 25.6 µs), so index k is at t = 1.00096 k s.
# Another base run: BASE_KEY=<its traverse key> and SET="--set seed=2 ..." (the settings it was
# made with besides Δt and distance, which every fork then repeats), e.g. session 15's fourth batch:
#   BASE_KEY=8310e027c6a3… SET="--set seed=2" … forks.sh 30 3 114   (the seed-2 4 Δt_ref base case)
# VARIANTS="ref x8" skips the 4 Δt_ref forks (forks.py compares each step where it ran).
set -u
SET=${SET:-}
VARIANTS=${VARIANTS:-ref x4 x8}
: "${DRAGNET:?}" "${STORE:?}" "${OUT:?}"
first=${1:-30}; stride=${2:-3}; last=${3:-84}
tau=2.0
mkdir -p "$OUT"
if [ -n "${BASE_KEY:-}" ]; then
  key=$BASE_KEY
else
  if [ ! -s "$OUT/base8.json" ]; then
    RAYON_NUM_THREADS=2 "$DRAGNET" traverse data/scenes/paper.toml --set integration.dt=2.56e-5 \
      --set traverse.distance=0.240 --store "$STORE" --json > "$OUT/base8.json" 2> "$OUT/base8.err"
    base=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['artifact'])" "$OUT/base8.json")
    RAYON_NUM_THREADS=2 "$DRAGNET" analyze "$base" --chain-frames 0 --no-figures --vtk-every 0 \
      --store "$STORE" --out "$OUT/ana-base" --json > "$OUT/base8.ana.json"
  fi
  key=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['key'])" "$OUT/base8.json")
fi
# One job line per (checkpoint, step): t0, checkpoint id, name, Δt. Start times in van der
# Corput order, so that a batch cut short still spreads over the window.
"$DRAGNET" log --store "$STORE" --json | python3 -c "
import json, sys
key, first, stride, last = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
cps = {}
for line in sys.stdin:
    e = json.loads(line)
    if e['type'] == 'checkpoint' and e['key'].startswith(key):
        cps[e['step']] = (e['t'], e['object'])
ts = [cps[s] for s in sorted(cps)]
pick = [ts[k] for k in range(first, last + 1, stride)]
def vdc(i):
    r, f = 0.0, 0.5
    while i:
        r += f * (i & 1); i >>= 1; f /= 2
    return r
for i in sorted(range(len(pick)), key=vdc):
    t, o = pick[i]
    for name, dt in (('ref', '3.2e-6'), ('x4', '1.28e-5'), ('x8', '2.56e-5')):
        if name in sys.argv[5].split():
            print(f'{t:.5f} {o} {name} {dt}')
" "$key" "$first" "$stride" "$last" "$VARIANTS" > "$OUT/jobs-$first-$stride-$last.txt"
fork() {
  local t=$1 cp=$2 name=$3 dt=$4
  local out=$OUT/fork-$t-$name
  [ -s "$out.ana.json" ] && return 0
  local d start mid run
  d=$(python3 -c "print(f'{2.7e-3 * ($t + $tau):.9f}')")
  start=$(date +%s)
  # shellcheck disable=SC2086 # SET is a list of --set options
  RAYON_NUM_THREADS=1 "$DRAGNET" traverse data/scenes/paper.toml --from "$cp" $SET \
    --set integration.dt="$dt" --set traverse.distance="$d" --store "$STORE" --json \
    > "$out.json" 2> "$out.err" || { echo "traverse failed" >> "$out.err"; return 0; }
  mid=$(date +%s)
  run=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['artifact'])" "$out.json")
  RAYON_NUM_THREADS=1 "$DRAGNET" analyze "$run" --chain-frames 0 --no-figures --vtk-every 0 \
    --store "$STORE" --out "$OUT/ana-$t-$name" --json > "$out.ana.json.tmp" 2>> "$out.err" &&
    mv "$out.ana.json.tmp" "$out.ana.json"
  echo "$t $name dt=$dt traverse_s=$((mid - start)) analyze_s=$(($(date +%s) - mid))" >> "$OUT/timings.txt"
}
export -f fork
export DRAGNET STORE OUT tau SET
xargs -P 2 -L 1 bash -c 'fork "$@"' _ < "$OUT/jobs-$first-$stride-$last.txt"

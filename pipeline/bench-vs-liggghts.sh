#!/usr/bin/env bash
# Side-by-side benchmark: dragnet and Debian's LIGGGHTS 3.8 on the same packing (the paper's
# φ = 0.76 scene, exported from dragnet), the same number of steps, 1 and 2 threads/ranks.
# Usage: bash pipeline/bench-vs-liggghts.sh [STEPS]   (default 5000; run it on an idle machine)
# Installs liggghts and openmpi-bin with apt if they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-5000}
store=${DRAGNET_STORE:-dragnet-store}
command -v liggghts > /dev/null || apt-get install -y -qq --no-install-recommends liggghts openmpi-bin > /dev/null
cargo build --release --quiet
bin=target/release/dragnet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pack=$("$bin" pack data/scenes/paper.toml --store "$store" --json 2> /dev/null \
  | python3 -c 'import json,sys; print(json.load(sys.stdin)["artifact"])')
"$bin" export "$pack" --format liggghts --out "$work/pack.data" --store "$store" > /dev/null
cp pipeline/liggghts/bench.in "$work/"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
(cd "$work" && stdbuf -o0 liggghts -var data pack.data -var nrun "$steps" -in bench.in -log none > l1.out 2>&1)
(cd "$work" && mpirun -np 2 stdbuf -o0 liggghts -var data pack.data -var nrun "$steps" -in bench.in -log none > l2.out 2>&1)
"$bin" bench data/scenes/paper.toml --store "$store" --steps "$steps" --warmup 500 --threads 1,2 --json \
  > "$work/dragnet.json" 2> /dev/null
python3 - "$work" "$steps" <<'PY'
import json, re, sys
work, steps = sys.argv[1], int(sys.argv[2])
def liggghts(f):
    out = open(f"{work}/{f}").read()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    loop, atoms = float(m.group(1)), int(m.group(4))
    z = re.findall(r"^\s+\d+\s+\d+\s+\S+\s+(\S+)\s+\S+\s*$", out, re.M)
    return loop / (int(m.group(3)) * (atoms - 1)) * 1e9, z[-1] if z else "?"
l1, z1 = liggghts("l1.out")
l2, z2 = liggghts("l2.out")
d = {r["threads"]: r for r in json.load(open(f"{work}/dragnet.json"))["results"]}
d1, d2 = d[1]["ns_per_particle_step"], d[2]["ns_per_particle_step"]
print(f"same packing, {steps} steps, ns per particle-step:")
print(f"  {'':8} {'dragnet':>9} {'LIGGGHTS':>9} {'ratio':>6}")
print(f"  {'1 core':8} {d1:9.1f} {l1:9.1f} {l1/d1:6.1f}x   (Z: dragnet {d[1]['z']:.2f}, LIGGGHTS {z1})")
print(f"  {'2 cores':8} {d2:9.1f} {l2:9.1f} {l2/d2:6.1f}x")
print(f"  speed-up 1 -> 2: dragnet {d1/d2:.2f}x, LIGGGHTS {l1/l2:.2f}x")
PY

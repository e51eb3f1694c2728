#!/bin/bash
# Instructions per particle-step of one binary's step on the default packing, 1 thread, as
# the difference of two cachegrind runs (100 and 500 steps, no warm-up), so that loading the
# packing cancels; needs valgrind. From the repository root:
#   data/validation/probes/instructions.sh BIN [OUTDIR]   (per-line counts: cg_annotate OUTDIR/cg-500.out)
bin=$1; out=${2:-$(mktemp -d)}; mkdir -p "$out"
# The packing first, natively (cached in the store, DRAGNET_STORE or ./dragnet-store).
"$bin" pack data/scenes/paper.toml --set integration.dt=2.56e-5 > /dev/null 2>&1
for s in 100 500; do
  valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file="$out/cg-$s.out" "$bin" bench \
    data/scenes/paper.toml --set integration.dt=2.56e-5 --threads 1 --steps $s --warmup 0 --json \
    > "$out/cg-$s.json" 2> "$out/cg-$s.err"
done
refs() { grep "I *refs" "$out/cg-$1.err" | awk '{gsub(",", "", $4); print $4}'; }
grains=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["grains"])' "$out/cg-500.json")
echo "$(( ($(refs 500) - $(refs 100)) / 400 / grains )) instructions per particle-step ($out)"

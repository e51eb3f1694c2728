#!/bin/bash
# Two 1-thread bench processes at once against one 2-thread process, on the traversed state of
# probes/ab-traversed.sh (the study paused), three rounds, from the repository root:
#   data/validation/probes/jobs-vs-threads.sh [BIN]   (session 33)
B=${1:-target/release/dragnet}
args=(data/scenes/paper.toml --set integration.dt=1.28e-5 --set traverse.distance=0.120 --set pack.phi=0.76 --set traverse.v0=0.0005 --set seed=1
  --steps 1500 --repeat 6 --json --from dc7f0aa472a9 --at 120 --store "${STORE:-/work/runs/store-study30}")
p() { python3 -c '
import json, sys
for c in json.load(sys.stdin)["results"]:
    print(sys.argv[1], "T%d fastest %.2f mean %.2f %s" % (c["threads"], c["ns_fastest"], c["ns_per_particle_step"], c["final_state"][:12]))' "$1"; }
for r in 1 2 3; do
  $B bench "${args[@]}" --threads 1 2>/dev/null | p "r$r solo-1T" 
  ( $B bench "${args[@]}" --threads 1 2>/dev/null | p "r$r pair-a" ) &
  ( $B bench "${args[@]}" --threads 1 2>/dev/null | p "r$r pair-b" ) &
  wait
  $B bench "${args[@]}" --threads 2 2>/dev/null | p "r$r one-2T"
done

#!/bin/bash
# A/B of dragnet binaries on a traversed state of the study: run dc7f0aa472a9 (V0 = 0.5 mm/s, seed 1) at t = 120 s,
# in the store STORE (default /work/runs/store-study30), alternating round by round; prints round, binary, threads,
# fastest block, mean (ns per particle-step), final state (which must agree), Z.
#   ROUNDS=3 THREADS=1 STORE=… data/validation/probes/ab-traversed.sh BIN_A BIN_B ...
ROUNDS=${ROUNDS:-3}; THREADS=${THREADS:-1}
args=(data/scenes/paper.toml --set integration.dt=1.28e-5 --set traverse.distance=0.120 --set pack.phi=0.76 --set traverse.v0=0.0005 --set seed=1
  --threads "$THREADS" --steps 1500 --repeat 4 --json --from dc7f0aa472a9 --at 120 --store "${STORE:-/work/runs/store-study30}")
for r in $(seq "$ROUNDS"); do for b in "$@"; do
  "$b" bench "${args[@]}" 2> /tmp/abt.err | python3 -c '
import json, sys
for c in json.load(sys.stdin)["results"]:
    print(sys.argv[1], sys.argv[2], "T%d %.2f %.2f %s z=%.3f" % (c["threads"], c["ns_fastest"], c["ns_per_particle_step"], c["final_state"][:12], c["z"]))' "$r" "$(basename "$b")" || tail -3 /tmp/abt.err
done; done

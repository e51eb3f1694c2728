#!/bin/bash
# A/B of dragnet binaries, alternating round by round (this VM's speed moves within minutes),
# from the repository root. Prints per run: round, binary, threads, fastest block, mean (ns per
# particle-step), final state (which must agree), Z.
#   FROM=RUN (a traverse of the paper scene with these two --sets, e.g. ca2119c3d50e; empty: the packing)
#   ROUNDS=3 THREADS=1 STEPS=1500 REPEAT=4 SCALE=1 data/validation/probes/ab.sh BIN_A BIN_B ...
ROUNDS=${ROUNDS:-3}; THREADS=${THREADS:-1}; STEPS=${STEPS:-1500}; REPEAT=${REPEAT:-4}
FROM=${FROM-}; SCALE=${SCALE:-1}
args=(data/scenes/paper.toml --set integration.dt=2.56e-5 --set traverse.distance=0.240
  --threads "$THREADS" --steps "$STEPS" --repeat "$REPEAT" --scale "$SCALE" --json)
[ -n "$FROM" ] && args+=(--from "$FROM" --at 60)
for r in $(seq "$ROUNDS"); do
  for b in "$@"; do
    "$b" bench "${args[@]}" 2> /dev/null | python3 -c '
import json, sys
for c in json.load(sys.stdin)["results"]:
    print(sys.argv[1], sys.argv[2], "T%d %.2f %.2f %s z=%.3f" % (c["threads"], c["ns_fastest"],
          c["ns_per_particle_step"], c["final_state"][:12], c["z"]))' "$r" "$(basename "$b")"
  done
done

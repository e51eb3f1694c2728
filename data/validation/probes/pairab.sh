#!/bin/bash
# Paired A/B against a noisy host: ROUNDS runs of BIN_A and BIN_B, the order flipped every
# round, through probes/ab.sh (its FROM, THREADS, STEPS, REPEAT, SCALE apply); prints each run,
# the per-round ratio B/A of the fastest blocks and their median, and the fastest of each.
# A background job's process group in $PAUSE_PGID is stopped (SIGSTOP) for the whole A/B and
# resumed after. From the repository root:
#   FROM=ca2119c3d50e ROUNDS=10 data/validation/probes/pairab.sh BIN_A BIN_B
A=$1; B=$2; R=${ROUNDS:-10}; out=$(mktemp)
[ -n "$PAUSE_PGID" ] && kill -STOP -"$PAUSE_PGID"
for r in $(seq "$R"); do
  if [ $((r % 2)) = 1 ]; then order="$A $B"; else order="$B $A"; fi
  # shellcheck disable=SC2086
  ROUNDS=1 bash data/validation/probes/ab.sh $order | sed "s/^1/$r/"
done | tee "$out"
[ -n "$PAUSE_PGID" ] && kill -CONT -"$PAUSE_PGID"
python3 - "$(basename "$A")" "$(basename "$B")" "$out" <<'PY'
import sys, statistics, collections
a, b, path = sys.argv[1:4]
runs = collections.defaultdict(dict)
for line in open(path):
    f = line.split()
    runs[f[0]][f[1]] = float(f[3])
ratios = [r[b] / r[a] for r in runs.values() if a in r and b in r]
print("B/A per round:", " ".join("%.3f" % x for x in ratios))
print("median B/A %.3f, B faster in %d of %d; fastest A %.2f B %.2f" % (
    statistics.median(ratios), sum(x < 1 for x in ratios), len(ratios),
    min(r[a] for r in runs.values()), min(r[b] for r in runs.values())))
PY
rm -f "$out"

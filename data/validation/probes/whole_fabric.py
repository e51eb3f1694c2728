# Fabric (Z, rho of all / bearing / dissipative contacts; ROI and whole cell) over the ROI
# window and over t >= 30 s, with Z_dis/Z_bear and rho_bear/rho_dis (row 15's readings).
# Usage: whole_fabric.py ANALYSIS_DIR/fabric.parquet ...
import sys, pyarrow.parquet as pq
for path in sys.argv[1:]:
    d = pq.read_table(path).to_pydict()
    rows = list(zip(d['t'], d['network'], d['region'], d['n'], d['z'], d['rho']))
    print(path)
    for win in [(29.6, 88.9), (30.0, 1e9)]:
        for reg in ['all', 'roi']:
            out = []
            for net in ['all', 'bearing', 'dissipative']:
                sel = [(z, r) for (t, nw, rg, n, z, r) in rows if nw == net and rg == reg and win[0] <= t <= win[1] and n > 0]
                k = len(sel)
                out.append((net, k, sum(s[0] for s in sel)/k, sum(s[1] for s in sel)/k))
            zb, rb = out[1][2], out[1][3]; zd, rd = out[2][2], out[2][3]
            print(f"  window {win} region {reg}: " + "; ".join(f"{n} Z {z:.3f} rho {r:.3f} (k={k})" for n, k, z, r in out) + f"; Zd/Zb {zd/zb:.3f} rb/rd {rb/rd:.2f}")

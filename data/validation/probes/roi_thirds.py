# ROI and whole-cell fabric (Z, rho of all / bearing / dissipative contacts) in the five
# windows of the base case: the ROI window's four 40 mm quarters and the 30 s after it.
# Usage: roi_thirds.py ANALYSIS_DIR/fabric.parquet ...
import sys, pyarrow.parquet as pq
bins=[(29.6,44.4),(44.4,59.3),(59.3,74.1),(74.1,88.9),(88.9,118.6)]
for path in sys.argv[1:]:
    d = pq.read_table(path).to_pydict()
    rows = list(zip(d['t'], d['network'], d['region'], d['n'], d['z'], d['rho']))
    print(path)
    for reg in ['roi','all']:
      for b in bins:
        v={}
        for net in ['all','bearing','dissipative']:
            sel=[(z,r) for (t,nw,rg,n,z,r) in rows if nw==net and rg==reg and b[0]<=t<b[1] and n>0]
            v[net]=(sum(s[0] for s in sel)/max(1,len(sel)), sum(s[1] for s in sel)/max(1,len(sel)), len(sel))
        print(f"  {reg} t {b[0]:5.1f}-{b[1]:5.1f}: all {v['all'][0]:.3f}/{v['all'][1]:.3f} bear {v['bearing'][0]:.3f}/{v['bearing'][1]:.3f} dis {v['dissipative'][0]:.3f}/{v['dissipative'][1]:.3f} ratio {v['bearing'][1]/max(1e-9,v['dissipative'][1]):.2f} k={v['all'][2]}")

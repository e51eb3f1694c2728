"""Region fabric of an analysis (its fabric.parquet, read with pyarrow): ρ and Z of each region
I–IX over the first and the last 5 s, the range of ρ over the last 20 s (0 when nothing
rearranges there), and the left/right ratios of docs/PHYSICS.md §8 rows 17 and 18.
Usage: python3 regions.py FABRIC.parquet"""
import sys
import numpy as np
import pyarrow.parquet as pq
d = pq.read_table(sys.argv[1]).to_pydict()
T = np.array(d['t']); N = np.array(d['network']); R = np.array(d['region'])
Z = np.array(d['z']); RHO = np.array(d['rho']); NN = np.array(d['n'])
end = T.max()
print(f"end t = {end:.2f} s")
out = {}
for r in ['I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX']:
    m = (N == 'all') & (R == r)
    tt, z, rho, n = T[m], Z[m], RHO[m], NN[m]
    first, last, last20 = tt <= 5, tt >= end - 5, tt >= end - 20
    spread = rho[last20].max() - rho[last20].min()
    out[r] = (rho[first].mean(), rho[last].mean(), z[first].mean(), z[last].mean())
    print(f"{r:5s} rho {rho[first].mean():.4f} -> {rho[last].mean():.4f}   Z {z[first].mean():.3f} -> {z[last].mean():.3f} "
          f"(dZ {z[last].mean() - z[first].mean():+.3f})   rho range over the last 20 s {spread:.4f}")
L, Rt, O = ['I', 'IV', 'VII'], ['III', 'VI', 'IX'], ['II', 'III', 'V', 'VI', 'VIII', 'IX']
print(f"left/right rho, last 5 s: {np.mean([out[r][1] for r in L]) / np.mean([out[r][1] for r in Rt]):.2f}")
print(f"dZ left {np.mean([out[r][3] - out[r][2] for r in L]):+.3f}, other six {np.mean([out[r][3] - out[r][2] for r in O]):+.3f}")

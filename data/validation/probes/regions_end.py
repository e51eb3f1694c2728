# Rows 17-18: each region's rho and Z (all contacts), first 5 s and last 5 s, and the
# random-direction floor sqrt(pi Z / (2 n)) of the last 5 s, for each run given.
import sys, math, pyarrow.parquet as pq
regs = ['I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX']
for d in sys.argv[1:]:
    rs = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if r['network'] == 'all']
    tmax = max(r['t'] for r in rs)
    def m(g, a, b, f):
        v = [f(r) for r in rs if r['region'] == g and a <= r['t'] <= b]
        return sum(v) / len(v)
    print(d, 'tmax %.1f' % tmax)
    for g in regs:
        print('  %-4s rho %.3f -> %.3f  Z %.3f -> %.3f  floor %.3f  n %.0f' % (g, m(g, 0, 5, lambda r: r['rho']), m(g, tmax - 5, tmax, lambda r: r['rho']),
              m(g, 0, 5, lambda r: r['z']), m(g, tmax - 5, tmax, lambda r: r['z']), m(g, tmax - 5, tmax, lambda r: math.sqrt(math.pi * r['z'] / (2 * r['n']))), m(g, tmax - 5, tmax, lambda r: r['n'])))

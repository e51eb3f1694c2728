# Per-region rho and Z (all contacts) in successive windows of a run's fabric table.
import sys, pyarrow.parquet as pq
d = sys.argv[1]; w = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
rs = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if r['network'] == 'all']
tmax = max(r['t'] for r in rs)
regs = ['I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX']
print('t window | ' + ' | '.join(regs))
t = 0.0
while t < tmax:
    row = []
    for g in regs:
        v = [r for r in rs if r['region'] == g and t <= r['t'] < t + w]
        row.append('%.3f/%.2f' % (sum(x['rho'] for x in v) / len(v), sum(x['z'] for x in v) / len(v)) if v else '-')
    print('%5.1f-%5.1f | ' % (t, t + w) + ' | '.join(row)); t += w

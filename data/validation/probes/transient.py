# Whole-system Z and rho (all contacts): t = 0, mean over t <= 5 s, 5-10, 10-20, 20-30 s.
import sys, pyarrow.parquet as pq
for d in sys.argv[1:]:
    rs = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if r['region'] == 'all' and r['network'] == 'all']
    def m(a, b, k):
        v = [r[k] for r in rs if a <= r['t'] <= b]
        return sum(v) / len(v) if v else float('nan')
    print(d, ' '.join('[%g-%g] Z %.3f rho %.4f' % (a, b, m(a, b, 'z'), m(a, b, 'rho')) for a, b in [(0, 0), (0, 5), (5, 10), (10, 20), (20, 30)]))

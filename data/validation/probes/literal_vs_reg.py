# Literal vs regularized at dt_ref, same packing (seed 1), over a common time window:
# frames (bearing threshold = mean |F|, reach) and fabric by region.
import sys, pyarrow.parquet as pq, statistics as st
A, B, t0, t1 = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
def frames(d):
    t = pq.read_table(d + '/frames.parquet').to_pylist()
    return [r for r in t if t0 <= r['t'] <= t1]
def fab(d):
    t = pq.read_table(d + '/fabric.parquet').to_pylist()
    return [r for r in t if t0 <= r['t'] <= t1]
for name, d in (('A', A), ('B', B)):
    fr = frames(d)
    print(name, d, 'frames', len(fr))
    for k in ('threshold', 'contacts', 'bearing', 'reach'):
        v = [r[k] for r in fr]
        print('  %-10s mean %.4g  first %.4g  last %.4g' % (k, st.mean(v), v[0], v[-1]))
    fb = fab(d)
    for net in ('all', 'bearing'):
        print('  network', net)
        for reg in ('all', 'roi', 'I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX'):
            rows = [r for r in fb if r['network'] == net and r['region'] == reg]
            first = [r for r in rows if r['t'] <= t0 + 1.0]
            last = [r for r in rows if r['t'] >= t1 - 1.0]
            f = lambda rs, k: st.mean([r[k] for r in rs])
            print('    %-4s Z %.3f -> %.3f   rho %.3f -> %.3f   n %d -> %d' % (reg, f(first, 'z'), f(last, 'z'), f(first, 'rho'), f(last, 'rho'), f(first, 'n'), f(last, 'n')))

# Radjai et al. (1998): the weak network's anisotropy is orthogonal to the strong one's.
# Per frame, cos 2(theta_bear - theta_dis) (-1: orthogonal, +1: aligned), its mean over t0..t1
# (and weighted by rho_b rho_d), and the bearing network's mean direction against the x axis.
import sys, math, pyarrow.parquet as pq
t0, t1, region = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
for d in sys.argv[4:]:
    rows = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if t0 <= r['t'] <= t1 and r['region'] == region]
    by = {}
    for r in rows:
        by.setdefault(r['t'], {})[r['network']] = r
    c, cw, w, cb = [], 0.0, 0.0, []
    for t, f in by.items():
        b, di = f.get('bearing'), f.get('dissipative')
        if not b or not di or b['rho'] != b['rho'] or di['rho'] != di['rho']:
            continue
        x = math.cos(2 * (b['angle'] - di['angle']))
        c.append(x); cw += b['rho'] * di['rho'] * x; w += b['rho'] * di['rho']
        cb.append(math.cos(2 * b['angle']))
    print('%s %s: %d frames, <cos 2(tb - td)> %+.2f (rho-weighted %+.2f); bearing <cos 2 tb> %+.2f' % (d, region, len(c), sum(c) / len(c), cw / w, sum(cb) / len(cb)))

# Means over t0..t1 of a run's analysis tables: drag (interval means, every series row),
# ROI fabric of all / bearing / dissipative contacts, mean contact force and reach.
import sys, pyarrow.parquet as pq, statistics as st
t0, t1 = float(sys.argv[1]), float(sys.argv[2])
print('| run | F_D,total (N) | F_D,contact | ROI Z, rho | bearing Z, rho | dissipative Z, rho | rho_b/rho_d | mean force (mN) | reach (mm) |')
print('|---|---|---|---|---|---|---|---|---|')
for d in sys.argv[3:]:
    dr = [r for r in pq.read_table(d + '/drag.parquet').to_pylist() if t0 < r['t'] <= t1]
    fb = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if t0 <= r['t'] <= t1 and r['region'] == 'roi']
    fr = [r for r in pq.read_table(d + '/frames.parquet').to_pylist() if t0 <= r['t'] <= t1]
    m = lambda rs, k: st.mean([r[k] for r in rs if r[k] == r[k]])
    net = lambda n: [r for r in fb if r['network'] == n]
    rb, rd = m(net('bearing'), 'rho'), m(net('dissipative'), 'rho')
    print('| %s | %.4f | %.4f | %.3f, %.3f | %.3f, %.3f | %.3f, %.3f | %.2f | %.3f | %.0f |' % (
        d, m(dr, 'fd_total_mean'), m(dr, 'fd_contact_mean'), m(net('all'), 'z'), m(net('all'), 'rho'),
        m(net('bearing'), 'z'), rb, m(net('dissipative'), 'z'), rd, rb / rd, 1e3 * m(fr, 'threshold'), 1e3 * m(fr, 'reach')))

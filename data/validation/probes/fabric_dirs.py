# ROI-window fabric: mean of the instantaneous rho against rho of the window-mean tensor
# (deviator (rho cos 2a, rho sin 2a) averaged), and the mean principal direction, per network.
import sys, math, pyarrow.parquet as pq
t0, t1 = float(sys.argv[1]), float(sys.argv[2]); region = sys.argv[3]
for d in sys.argv[4:]:
    rows = [r for r in pq.read_table(d + '/fabric.parquet').to_pylist() if t0 <= r['t'] <= t1 and r['region'] == region]
    out = []
    for net in ['all', 'bearing', 'dissipative']:
        rs = [r for r in rows if r['network'] == net and r['rho'] == r['rho']]
        n = len(rs)
        mr = sum(r['rho'] for r in rs) / n
        c = sum(r['rho'] * math.cos(2 * r['angle']) for r in rs) / n
        s = sum(r['rho'] * math.sin(2 * r['angle']) for r in rs) / n
        z = sum(r['z'] for r in rs) / n
        nn = sum(r['n'] for r in rs) / n
        # rho of n grains whose Z n/2 contacts point in independent uniform directions: Z sqrt(pi/(4 Nc))
        floor = sum(math.sqrt(math.pi * r['z'] / (2 * r['n'])) for r in rs) / n
        out.append('%s: n %.0f Z %.3f <rho> %.3f |<R>| %.3f dir %+.0f deg; random-direction floor %.3f' % (net, nn, z, mr, math.hypot(c, s), math.degrees(0.5 * math.atan2(s, c)), floor))
    print(d, len(rows) // 3, 'frames'); print('   ' + '\n   '.join(out))

# <F_D,total> over t0..t1 with the standard error of 1 s block means (and of 2 s and 4 s blocks).
import sys, statistics as st, pyarrow.parquet as pq
t0, t1 = float(sys.argv[1]), float(sys.argv[2])
for d in sys.argv[3:]:
    dr = [r for r in pq.read_table(d + '/drag.parquet').to_pylist() if t0 < r['t'] <= t1]
    out = []
    for b in (1.0, 2.0, 4.0):
        blocks = {}
        for r in dr:
            blocks.setdefault(int((r['t'] - t0) // b), []).append(r['fd_total_mean'])
        ms = [st.mean(v) for v in blocks.values() if len(v) > 0.9 * b / 0.01]
        out.append('%gs-blocks SE %.4f (%d)' % (b, st.stdev(ms) / len(ms) ** 0.5, len(ms)))
    print(d, 'mean %.4f' % st.mean(r['fd_total_mean'] for r in dr), '; '.join(out))

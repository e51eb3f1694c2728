# ROI-window drag means over the first L mm of the ROI window vs the whole window, per seed,
# with a block standard error (blocks of 2 s), to size a shortened traverse (issue 13 item 2).
import sys, math, pyarrow.parquet as pq
V0 = 2.7e-3
t_in = 29.6296
for path in sys.argv[1:]:
    d = pq.read_table(path).to_pydict()
    t, f = d['t'], d['fd_total_mean']
    def mean_over(lo, hi):
        xs = [fi for ti, fi in zip(t, f) if lo < ti <= hi]
        n = len(xs); m = sum(xs)/n
        # 2 s blocks
        per = int(round(2.0/0.01)); blocks = [sum(xs[k:k+per])/per for k in range(0, n - per + 1, per)]
        nb = len(blocks); mb = sum(blocks)/nb
        se = math.sqrt(sum((b-mb)**2 for b in blocks)/(nb-1)/nb) if nb > 1 else float('nan')
        return m, se, nb
    full = mean_over(t_in, t_in + 0.160/V0)
    print(path, 'full window', '%.4f ± %.4f' % full[:2])
    for L in [20, 40, 60, 80, 120, 160]:
        m, se, nb = mean_over(t_in, t_in + L*1e-3/V0)
        print('  first %3d mm: %.4f ± %.4f (%+.1f %% of full)' % (L, m, se, 100*(m/full[0]-1)))
    # the transient: mean over successive 10 mm of travel from the start
    print('  approach, 20 mm bins from the start:', ' '.join('%.3f' % mean_over(k*0.02/V0, (k+1)*0.02/V0)[0] for k in range(6)))

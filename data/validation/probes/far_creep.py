# Row 20: per transverse chain, the largest creep DS_k/d_g of grains k >= 15 at the break
# (fraction 1.0), with the chain's length and life (chain_creep.ds is already over d_g).
import sys, pyarrow.parquet as pq
dg = 1.0  # ds is already in units of d_g
for d in sys.argv[1:]:
    ch = {r['chain']: r for r in pq.read_table(d + '/chains.parquet').to_pylist()}
    cr = pq.read_table(d + '/chain_creep.parquet').to_pylist()
    out = []
    for c, r in ch.items():
        if r['orientation'] != 'transverse' or not r['broke']:
            continue
        far = [x['ds'] for x in cr if x['chain'] == c and x['k'] >= 15 and x['fraction'] == 1.0]
        if far:
            out.append((max(far) / dg, r['length'], r['t_break'] - r['t_select'], r['t_select']))
    out.sort(reverse=True)
    print(d, len(out), 'chains with k >= 15;', sum(1 for o in out if o[0] >= 0.01), '>= 0.01 d_g; top:',
          ', '.join('%.4f (len %d, life %.2f s, t %.1f)' % o for o in out[:4]), '; median %.4f' % out[len(out) // 2][0])

import json, os, subprocess, sys
import numpy as np
npz = json.load(open(os.path.join(os.environ['WORK'], 'np_zt.json')))
B = os.environ['BUYOFU_BIN']
MAP = {'l': 'left', 'r': 'right'}
CLIP = 'HDM_bd_grabHighR_001_120'
report = {}
for cfg, db in [('V', os.path.join(os.environ['WORK'], 'linear.db')), ('V+RBF', os.path.join(os.environ['WORK'], 'rbf.db'))]:
    N = npz[cfg]
    test = N['test']
    rows = []
    clip_rows = []
    sc_corr = []
    for q, Q in N['queries'].items():
        words = q.split()
        text = ' '.join(MAP.get(w, w) for w in words)
        r = subprocess.run([B, '--db', db, 'search', text, '--in', 'test', '--source', 'manual', '--explain', '--top', '62', '--json'], capture_output=True, text=True)
        d = json.loads(r.stdout)
        bw = d['words']
        if len(bw) != len(words):
            print('word mismatch', q, bw, file=sys.stderr); continue
        tr = dict(zip(bw, words))  # buyofu word -> numpy word
        per = {}  # numpy pair key -> {clip: value}
        for h in d['hits']:
            for e in h['explain']:
                key = '+'.join(sorted(tr[w] for w in e['pair']))
                per.setdefault(key, {})[h['take_stem']] = e['normalised']
        for key, vals in Q['pairs'].items():
            if key not in per:
                print(cfg, q, 'pair missing in buyofu', key, file=sys.stderr); continue
            a = np.array([per[key].get(c, np.nan) for c in test]); b = np.array(vals)
            ok = ~np.isnan(a)
            rho = np.corrcoef(a[ok], b[ok])[0, 1]
            rows.append((q, key, ok.sum(), rho, float(np.mean(a[ok] - b[ok])), float(np.std(a[ok])), float(np.std(b[ok]))))
            i = test.index(CLIP)
            clip_rows.append((q, key, per[key].get(CLIP), vals[i]))
        # eq 11 without rivals: weighted mean over pairs
        ws = {'+'.join(sorted(tr[w] for w in e['pair'])): e['weight'] for h in d['hits'] for e in h['explain']}
        s_b = []
        for c in test:
            s_b.append(np.mean([ws[k] * per[k].get(c, np.nan) for k in Q['pairs'] if k in per]))
        s_b = np.array(s_b); s_n = np.array(Q['score'])
        ok = ~np.isnan(s_b)
        rb = np.argsort(np.argsort(-s_b[ok])); rn = np.argsort(np.argsort(-s_n[ok]))
        sc_corr.append((q, np.corrcoef(s_b[ok], s_n[ok])[0, 1], np.corrcoef(rb, rn)[0, 1]))
    report[cfg] = (rows, clip_rows, sc_corr)
    print(f'== {cfg}: {len(rows)} (query, pair) columns over the 62 test clips')
    r = np.array([x[3] for x in rows])
    print(f'  Pearson r of ZT-normed pair scores, buyofu vs numpy: median {np.median(r):.3f}, min {r.min():.3f}, max {r.max():.3f}')
    print(f'  mean difference (buyofu - numpy): median {np.median([x[4] for x in rows]):.3f}; sd buyofu {np.median([x[5] for x in rows]):.2f} numpy {np.median([x[6] for x in rows]):.2f}')
    sp = np.array([x[2] for x in sc_corr]); pr = np.array([x[1] for x in sc_corr])
    print(f'  eq-11 query scores: Pearson median {np.median(pr):.3f} (min {pr.min():.3f}); Spearman median {np.median(sp):.3f} (min {sp.min():.3f})')
    print(f'  clip {CLIP}:')
    for q, key, a, b in clip_rows:
        if 'grab' in q:
            print(f'    {q:30s} {key:14s} buyofu {a if a is None else round(a,3)}  numpy {b:.3f}')
    own = [(q, k, a, b) for q, k, a, b in clip_rows if a is not None]
    a = np.array([x[2] for x in own]); b = np.array([x[3] for x in own])
    print(f'    all {len(own)} pairs of the 11 queries for this clip: Pearson {np.corrcoef(a, b)[0,1]:.3f}, mean |diff| {np.mean(np.abs(a-b)):.3f}')
    for q, p, s in sc_corr: print(f'    {q:30s} Pearson {p:.3f} Spearman {s:.3f}')

# criteria.py CAND BASE [RESULTS]: per video, a candidate's IP / FVP / bidirectional AUROC against its
# no-video baseline's IP / FVP (EPE / TEPE px, from target_eval.sh's results.jsonl), and the issue's
# three outside criteria: FVP TEPE < IP with EPE no worse; FVP beats the baseline's FVP in TEPE with
# EPE no worse; AUROC >= 0.7.
import json, sys
cand, base = sys.argv[1], sys.argv[2]
rows = [json.loads(l) for l in open(sys.argv[3] if len(sys.argv) > 3 else 'results.jsonl')]
r = {(x['model'], x['seed'], x['mode']): x for x in rows}
seeds = sorted({s for (m, s, _) in r if m == cand})
f = lambda x: '%.3f / %.3f' % (x['EPE_px'], x['TEPE_px']) if x else '-'
print('| video | IP | FVP | AUROC | baseline IP | baseline FVP | criteria |\n|---|---|---|---|---|---|---|')
held = 0
for s in seeds:
    ip, fv, bi = (r.get((cand, s, m)) for m in ('ip', 'fvp', 'bidirectional'))
    bip, bfv = (r.get((base, s, m)) for m in ('ip', 'fvp'))
    ok = []
    if ip and fv: ok.append(fv['TEPE_px'] < ip['TEPE_px'] and fv['EPE_px'] <= ip['EPE_px'])
    if fv and bfv: ok.append(fv['TEPE_px'] < bfv['TEPE_px'] and fv['EPE_px'] <= bfv['EPE_px'])
    if bi: ok.append(bi['confidence_auroc'] >= 0.7)
    held += all(ok) and len(ok) == 3
    a = '%.3f' % bi['confidence_auroc'] if bi else '-'
    print(f"| {s} | {f(ip)} | {f(fv)} | {a} | {f(bip)} | {f(bfv)} | {''.join('y' if o else 'n' for o in ok)} |")
print(f'all three criteria hold on {held} of {len(seeds)} videos')
# Relative changes over the videos that have every run: FVP against IP and against the baseline's FVP.
full = [s for s in seeds if all(r.get(k) for k in ((cand, s, 'ip'), (cand, s, 'fvp'), (cand, s, 'bidirectional'), (base, s, 'fvp')))]
def change(num, den, key):
    c = [r[(cand, s, num)][key] / r[den(s)][key] - 1 for s in full]
    return f"mean {100 * sum(c) / len(c):+.1f}% ({100 * min(c):+.1f} to {100 * max(c):+.1f}), lower on {sum(x < 0 for x in c)} of {len(c)}"
if full:
    for key in ('EPE_px', 'TEPE_px'):
        print(f"FVP against IP, {key}: {change('fvp', lambda s: (cand, s, 'ip'), key)}")
        print(f"FVP against the baseline's FVP, {key}: {change('fvp', lambda s: (base, s, 'fvp'), key)}")
    a = [r[(cand, s, 'bidirectional')]['confidence_auroc'] for s in full]
    print(f"AUROC mean {sum(a) / len(a):.3f} ({min(a):.3f} to {max(a):.3f})")

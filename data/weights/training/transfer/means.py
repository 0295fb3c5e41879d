# means.py MODEL:MODE... [-- SEEDS...]: mean EPE / TEPE px (and AUROC where present) of results.jsonl rows
import json, sys
args = sys.argv[1:]; seeds = None
if '--' in args: i = args.index('--'); seeds = {int(s) for s in args[i + 1:]}; args = args[:i]
rows = [json.loads(l) for l in open('results.jsonl')]
for spec in args:
    m, mode = spec.split(':')
    x = [d for d in rows if d['model'] == m and d['mode'] == mode and (seeds is None or d['seed'] in seeds)]
    if not x: print(spec, 'no rows'); continue
    a = [d['confidence_auroc'] for d in x if 'confidence_auroc' in d]
    print(f"{spec:24s} n={len(x):2d} EPE {sum(d['EPE_px'] for d in x)/len(x):.3f} TEPE {sum(d['TEPE_px'] for d in x)/len(x):.3f}"
          + (f" AUROC {sum(a)/len(a):.3f} (min {min(a):.3f})" if a else ''))

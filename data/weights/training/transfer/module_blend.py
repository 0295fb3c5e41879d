# module_blend.py OUT W GROUPS...: the embedded checkpoint blended toward P by W in the named module
# groups only (a group is a name of G below, or a tensor-name prefix ending in '.', e.g. stem_2.);
# reads both as f32 (tistsl convert --storage f32) from the current directory ($IN: another f32
# file to blend toward P, e.g. the baseline's).
import sys, os; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); from safetensors_io import *
G={'feat':['feature.','stem_2.','stem_4.','conv.','desc.','corr_stem.','corr_feature_att.','cost_agg.','classifier.'],
   'up':['spx.','spx_2.','spx_4.'],
   'ctx':['cnet.','context_zqr_convs.'],
   'upd':['update_block.','fusion.','spx_gru.','spx_2_gru.']}
out=sys.argv[1]; w=float(sys.argv[2]); pre=[p for g in sys.argv[3:] for p in (G[g] if g in G else [g])]
a,ma=load(os.environ.get('IN','tistsl_small_synthetic.f32.safetensors')); p,_=load('source_pretrained.f32.safetensors')
n=0
for k in a:
    if a[k][1]=='F32' and any(k.startswith(x) for x in pre):
        a[k]=(((1-w)*a[k][0].astype(np.float64)+w*p[k][0].astype(np.float64)).astype(np.float32),'F32'); n+=1
    elif any(k.startswith(x) for x in pre) and 'running' not in k and 'num_batches' not in k: print('skip',k)
print(out,n,'tensors blended')
save(out,a,ma)

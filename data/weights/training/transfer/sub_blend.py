# sub_blend.py OUT W PREFIX...: embedded blended toward P by W on tensors whose names start with a prefix
import sys,os; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); from safetensors_io import *
out=sys.argv[1]; w=float(sys.argv[2]); pre=sys.argv[3:]
a,ma=load(os.environ.get('IN','tistsl_small_synthetic.f32.safetensors')); p,_=load('source_pretrained.f32.safetensors'); n=0
for k in a:
    if a[k][1]=='F32' and any(k.startswith(x) for x in pre):
        a[k]=(((1-w)*a[k][0].astype(np.float64)+w*p[k][0].astype(np.float64)).astype(np.float32),'F32'); n+=1
print(out,n); save(out,a,ma)

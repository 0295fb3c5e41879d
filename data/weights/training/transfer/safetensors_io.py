# Minimal safetensors read/write with numpy (F32/F16/I8/I64), for module_blend.py.
import json, struct, numpy as np, sys
def load(p):
    b=open(p,'rb').read(); n=struct.unpack('<Q',b[:8])[0]; h=json.loads(b[8:8+n]); base=8+n
    meta=h.pop('__metadata__',{}); t={}
    for k,v in h.items():
        dt={'F32':np.float32,'I64':np.int64,'F16':np.float16,'I8':np.int8}[v['dtype']]
        s,e=v['data_offsets']; t[k]=(np.frombuffer(b[base+s:base+e],dtype=dt).reshape(v['shape']),v['dtype'])
    return t,meta
def save(p,t,meta):
    h={}; off=0; blobs=[]
    for k in sorted(t):
        a,dt=t[k]; by=np.ascontiguousarray(a).tobytes(); h[k]={'dtype':dt,'shape':list(a.shape),'data_offsets':[off,off+len(by)]}; off+=len(by); blobs.append(by)
    h['__metadata__']=meta; hj=json.dumps(h).encode(); hj+=b' '*((8-len(hj)%8)%8)
    open(p,'wb').write(struct.pack('<Q',len(hj))+hj+b''.join(blobs))

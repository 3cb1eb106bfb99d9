"""Per-episode statistics of a saved PIPER replay buffer (`checkpoint/replay.bin`
of a Push/Slide/PickAndPlace run): the share of episodes in which the object
moved, and how close the gripper came to it, in five chunks from the oldest
stored episode to the newest.

Usage: python3 bench/replay_stats.py RUN_DIR/checkpoint/replay.bin
Record layout: protocol/src/transition.rs, module `bytes` (layout 2: 1 252 bytes a record,
layout 3: 1 360; the fields read here sit at the same offsets in both).
"""
import struct, sys, numpy as np
b=open(sys.argv[1],'rb').read()
assert b[:8]==b'PIPERRB1'
m,neps,head,stored,filled=struct.unpack('<5Q',b[8:48])
off=48
lengths=struct.unpack('<%dQ'%neps,b[off:off+8*neps]); off+=8*neps
MAX_OBS=25
REC={2: 1252, 3: 1360}[struct.unpack('<I', b[off:off+4])[0]] if filled else 0
# 6 u32, episode u64, step u32, free_dofs u32, 4 flag bytes, reward f32
hdr=4*6+8+4+4+4+4
moved=[];grip_obj=[]
for e in range(filled):
    L=lengths[e]
    recs=b[off:off+L*REC]; off+=L*REC
    f=lambda i,start,n: np.frombuffer(recs[i*REC+start:i*REC+start+4*n],dtype='<f4')
    base_ag=hdr+8*MAX_OBS
    moved.append(np.linalg.norm(f(L-1,base_ag+12,3)-f(0,base_ag,3)))
    grip_obj.append(min(np.linalg.norm(f(i,hdr,MAX_OBS)[6:9]) for i in range(L)))
moved=np.array(moved); g=np.array(grip_obj)
n=len(moved); step=max(1,n//5)
for lo in range(0,n,step):
    mm=moved[lo:lo+step]; gg=g[lo:lo+step]
    print(f"episodes {lo}-{lo+len(mm)}: object moved >1cm {np.mean(mm>0.01):.3f} >5cm {np.mean(mm>0.05):.3f}; min grip-object dist <5cm {np.mean(gg<0.05):.3f}, median {np.median(gg):.3f} m")

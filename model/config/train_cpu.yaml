# What this 2-core machine can train (issue #15's recipe; docs/TRAINING.md says how it was chosen).
# 4,096 points per view (the ball query samples each ball uniformly at any density, see
# model/net/pointnet2.py), batch 4, Adam 1e-3 held flat, then cosine; the decoders' last level and the
# losses run at 1,024 points per view (half of them object points); multi-candidate labels (the
# loss default); estimated normals as three more input features (the proxy's best fast-scorer AP).
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 2000
out: runs/cpu
num_points: 4096
val_num_points: 20000
batch_size: 4
steps: 3000
lr: 0.001
warmup_steps: 100
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
workers: 1
threads: 2
checkpoint_every: 100
network: {normals: true}

# What this 2-core machine can train. 4,096 points per view: the ball query samples the first 32
# points of each (randomly ordered) ball, so the grouped neighbourhoods have the same distribution
# at 4,096 as at the 20,000 used at inference, at a fifth of the decoder cost. Batch 4, Adam 1e-3.
train: [data/train]
val: [data/seen]
val_views: 40
out: runs/cpu
num_points: 4096
val_num_points: 20000
batch_size: 4
epochs: 40
lr: 0.001
lr_step_epochs: 2
lr_gamma: 0.5
workers: 1
threads: 2
checkpoint_every: 50

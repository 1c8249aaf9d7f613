# The single-view overfit check (issue #15): one view, no augmentation, a batch of 4 subsamples
# of it, validated on 4 other subsamples of it in eval mode (running batch-norm statistics):
#   python -m model.training.train --config model/config/overfit.yaml --out runs/overfit [--set loss.labels=single]
train: [model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz]
val: [model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz, model/data/sample/scene_000000_view_00.npz]
val_views: 4
val_every: 50
out: runs/overfit
num_points: 4096
val_num_points: 4096
batch_size: 4
steps: 200
lr: 0.001
warmup_steps: 20
decay_start: 1.0
decode_points: 1024
workers: 0
threads: 2
checkpoint_every: 100000
augment: {rotate: false, jitter_sigma: 0.0, max_dropout: 0.0, color_jitter: 0.0}

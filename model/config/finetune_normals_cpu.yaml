# Surface normals as input features (issue #15, session 8): the bundled recipe
# (finetune_closing_teacher_cpu.yaml) with network.normals, the one change. On the proxy's 40
# held-out views at 20,000 points, "approach against the estimated normal" alone is 17.7 deg from
# the nearest candidate, where the bundled network is 21.2 and the camera ray 30.6
# (docs/TRAINING.md, "Normals as inputs"). Starts from the weights bundled at cdfd308; the input
# layers get zero columns for the normals (train.with_normal_inputs), so step 0 is those weights:
#   git show cdfd308:model/weights/sscl.safetensors > runs/init_cdfd308.safetensors
#   python -m model.training.train --config model/config/finetune_normals_cpu.yaml --budget-minutes 65
#   python -m model.training.card --run runs/finetune_normals --val data/seen --val-views 78 --choice-radius-deg 20
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 1000
out: runs/finetune_normals
num_points: 4096
val_num_points: 20000
batch_size: 4
lr: 0.001
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
network: {approach_bins: 300, closing_bins: 12, choice_radius_deg: 20.0, normals: true}
loss: {closing_teacher: true}
init_weights: runs/init_cdfd308.safetensors
workers: 1
threads: 2
checkpoint_every: 100

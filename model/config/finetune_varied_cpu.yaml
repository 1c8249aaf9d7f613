# Issue #23: the bundled recipe (finetune_normals_cpu.yaml, its decoding knobs kept) fine-tuned from
# the bundled weights on the varied world (data engine v2, split train_varied), with one change:
# network.height, each point's signed height above the support plane (model.geometry.support,
# RANSAC as the planner does without a camera pose), read in 5 cm units (network.height_unit: in
# metres the network learnt to ignore it). Its input column starts at zero weights
# (train.with_new_inputs), so step 0 is the bundled network. The ablation is this config with
# --set network.height=false (same budget, seed, data and validation views):
#   python -m model.data generate --split train_varied --scenes 1700 --views 4 --workers 2 --out data/train_varied
#   python -m model.data generate --split val_varied --scenes 24 --views 2 --out data/val_varied
#   python -m model.training.train --config model/config/finetune_varied_cpu.yaml --budget-minutes 60
#   python -m model.training.train --config model/config/finetune_varied_cpu.yaml --budget-minutes 60 \
#       --set network.height=false --set out=runs/finetune_varied_noheight
train: [data/train_varied]
val: [data/val_varied]
val_views: 40
val_every: 500
out: runs/finetune_varied
num_points: 4096
val_num_points: 20000
batch_size: 4
lr: 0.0005
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
network: {approach_bins: 300, closing_bins: 12, choice_radius_deg: 20.0, normal_prior: 8.0, refine_approach: true, normals: true, height: true, height_unit: 0.05}
loss: {closing_teacher: true}
init_weights: runs/init_711096f.safetensors  # the weights bundled before #23: git show 711096f:model/weights/sscl.safetensors > runs/init_711096f.safetensors
workers: 1
threads: 2
checkpoint_every: 100

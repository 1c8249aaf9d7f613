# The regression recipe of session 4: continue the weights bundled at 40c3529 (labels, loss, schedule, sparse
# decoding of train_cpu.yaml; the bundled network's inputs, so no normal features):
#   python -m model.training.train --config model/config/finetune_cpu.yaml --out runs/finetune --budget-minutes 22
#   python -m model.training.card --run runs/finetune --val data/seen --val-views 78
# The weights bundled in session 4 came from this (from those bundled at 40c3529); the bundled ones
# now come from finetune_bins_cpu.yaml (approach bins), which this network config cannot continue.
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 1000000
out: runs/finetune
num_points: 4096
val_num_points: 20000
batch_size: 4
steps: 2500
lr: 0.001
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
init_weights: model/weights/sscl.safetensors
workers: 1
threads: 2
checkpoint_every: 100

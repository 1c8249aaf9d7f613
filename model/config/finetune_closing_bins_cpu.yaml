# The closing-bin recipe (issue #15): as finetune_bins_cpu.yaml, and v_C classified too, over 12
# jaw-line angles about the chosen approach (a regressed v_C underfits: 42.6 deg against the
# nearest candidate on training views, 30 deg even where the approach is within 10 deg). Starts
# from the bundled approach-bin weights (commit 29adeca); the closing-bin head starts fresh:
#   git show 29adeca:model/weights/sscl.safetensors > runs/init_29adeca.safetensors
#   python -m model.training.train --config model/config/finetune_closing_bins_cpu.yaml --budget-minutes 70
#   python -m model.training.card --run runs/finetune_closing_bins --val data/seen --val-views 78
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 1000
out: runs/finetune_closing_bins
num_points: 4096
val_num_points: 20000
batch_size: 4
lr: 0.001
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
network: {approach_bins: 300, closing_bins: 12}
init_weights: runs/init_29adeca.safetensors
workers: 1
threads: 2
checkpoint_every: 100

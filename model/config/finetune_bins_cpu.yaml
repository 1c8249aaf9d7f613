# The approach-bin recipe (issue #15): v_A classified over 300 fixed directions, v_C predicted given
# the chosen one; the rest as finetune_cpu.yaml. Starts from the weights bundled at 40c3529 (the
# encoder and decoders; the new rotation heads start fresh), as the regression run of
# finetune_cpu.yaml did, so that the two compare at equal steps:
#   git show 40c3529:model/weights/sscl.safetensors > runs/init_40c3529.safetensors
#   python -m model.training.train --config model/config/finetune_bins_cpu.yaml --budget-minutes 80
#   python -m model.training.card --run runs/finetune_bins --val data/seen --val-views 78
# The bundled weights came from this. To continue them (same network), start from the committed file:
#   python -m model.training.train --config model/config/finetune_bins_cpu.yaml --out runs/continue \
#     --set init_weights=model/weights/sscl.safetensors --budget-minutes 60
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 1000
out: runs/finetune_bins
num_points: 4096
val_num_points: 20000
batch_size: 4
lr: 0.001
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
network: {approach_bins: 300}
init_weights: runs/init_40c3529.safetensors
workers: 1
threads: 2
checkpoint_every: 100

# The jaw-line head taught about good approaches (issue #15, session 7): as
# finetune_closing_bins_cpu.yaml, with loss.closing_teacher. There, v_C was learnt about the
# approach the network chose, which for most points lies outside every candidate's 15 deg
# (docs/TRAINING.md, "where the error is"), so its targets were the jaw lines of a wrong approach;
# here it is learnt about a random valid candidate's approach (snapped to its bin), and at inference
# it is still predicted about the chosen one. Starts from the weights bundled at b0ca2b4:
#   git show b0ca2b4:model/weights/sscl.safetensors > runs/init_b0ca2b4.safetensors
#   python -m model.training.train --config model/config/finetune_closing_teacher_cpu.yaml --budget-minutes 40
#   python -m model.training.card --run runs/finetune_closing_teacher --val data/seen --val-views 78
train: [data/train]
val: [data/seen]
val_views: 40
val_every: 1000
out: runs/finetune_closing_teacher
num_points: 4096
val_num_points: 20000
batch_size: 4
lr: 0.001
warmup_steps: 50
decay_start: 0.7
min_lr: 0.00001
decode_points: 1024
network: {approach_bins: 300, closing_bins: 12, choice_radius_deg: 20.0}
loss: {closing_teacher: true}
init_weights: runs/init_b0ca2b4.safetensors
workers: 1
threads: 2
checkpoint_every: 100

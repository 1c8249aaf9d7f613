# For GPUs, e.g. torchrun --nproc_per_node=8 -m model.training.train --config model/config/train_paper_gpu.yaml
# The paper (SSCL, Sec. IV-A) trains 80 epochs at batch 64 with lr 0.05 halved every 10 epochs; here
# the same budget in steps (80 epochs of 2,356 views at batch 64 = 2,945 steps is far too few for
# the grasp head, see docs/TRAINING.md), so the step count follows the peers' 60k-100k instead.
train: [data/train]
val: [data/seen]
out: runs/paper
num_points: 20000
batch_size: 8          # per process: 8 GPUs x 8 = 64
steps: 60000
lr: 0.001
warmup_steps: 500
decode_points: 2048
workers: 6

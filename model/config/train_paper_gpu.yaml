# The paper's schedule (SSCL, Sec. IV-A): Adam, lr 0.05 halved every 10 epochs, 80 epochs, batch 64.
# Meant for GPUs, e.g. torchrun --nproc_per_node=8 -m model.train --config model/config/train_paper_gpu.yaml
train: [data/train]
val: [data/seen]
out: runs/paper
num_points: 20000
batch_size: 8          # per process: 8 GPUs x 8 = 64
epochs: 80
lr: 0.05
lr_step_epochs: 10
lr_gamma: 0.5
workers: 6

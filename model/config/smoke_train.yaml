# A few steps on the committed sample (the tests and `python -m model.evaluation --small`).
train: [model/data/sample]
num_points: 2048
batch_size: 3
steps: 1000
warmup_steps: 1
val_every: 1000000
lr: 0.002
workers: 0
threads: 2
checkpoint_every: 1000
augment: {rotate: false, jitter_sigma: 0.0, max_dropout: 0.0, color_jitter: 0.0}

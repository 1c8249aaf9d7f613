"""Training: the dataset, losses, schedule, metrics, the training loop and the model card."""

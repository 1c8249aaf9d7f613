"""The benchmarks, in one place: the pipeline in-process and through HTTP beside Contact-GraspNet (pipeline), the
forward and training step (forward), torch.compile (compile), the worst request (worst_case) and the load test (loadtest)."""

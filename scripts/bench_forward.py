"""Forward-pass timing of the SSCL network at N points on this machine (median of several runs).

    python scripts/bench_forward.py [--points 20000] [--runs 7] [--weights model/weights/sscl.safetensors]
"""

import argparse
import statistics
import time

import torch

from model.network import SSCLNet, parameter_count


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--train-batch", type=int, default=4)
    parser.add_argument("--train-points", type=int, default=4096)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    network = SSCLNet().eval()
    generator = torch.Generator().manual_seed(0)
    xyz = torch.rand(1, args.points, 3, generator=generator) * torch.tensor([0.6, 0.6, 0.2]) + torch.tensor([0, 0, 0.5])
    features = torch.rand(1, args.points, 6, generator=generator)
    times = []
    with torch.inference_mode():
        network(xyz, features)
        for _ in range(args.runs):
            started = time.perf_counter()
            network(xyz, features)
            times.append(time.perf_counter() - started)
    print(f"parameters {parameter_count(network):,}; forward at {args.points} points: median {1000 * statistics.median(times):.0f} ms "
          f"(min {1000 * min(times):.0f}, max {1000 * max(times):.0f}) over {args.runs} runs, {args.threads} threads")
    network.train()
    xyz = xyz[:, : args.train_points].expand(args.train_batch, -1, -1).contiguous()
    features = features[:, : args.train_points].expand(args.train_batch, -1, -1).contiguous()
    steps = []
    for _ in range(3):
        started = time.perf_counter()
        outputs = network(xyz, features)
        sum(value.float().mean() for value in outputs.values()).backward()
        steps.append(time.perf_counter() - started)
    print(f"training step (forward + backward), batch {args.train_batch} x {args.train_points} points: "
          f"median {statistics.median(steps):.2f} s")


if __name__ == "__main__":
    main()

"""The learning-rate schedule, defined over the planned number of optimizer steps.

Linear warm-up over ``warmup_steps``, then the base rate until ``decay_start`` of the plan, then a
cosine down to ``min_lr`` at the last planned step (and ``min_lr`` after it). Nothing depends on
the size of an epoch, so a run over more views, or a resumed one, follows the same curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class StepSchedule:
    lr: float
    planned_steps: int
    warmup_steps: int = 100
    decay_start: float = 0.7
    min_lr: float = 1e-5

    def __post_init__(self) -> None:
        if self.planned_steps < 1:
            raise ValueError(f"planned_steps must be at least 1, got {self.planned_steps}")
        if not 0.0 <= self.decay_start <= 1.0:
            raise ValueError(f"decay_start must lie in [0, 1], got {self.decay_start}")

    def rate(self, step: int) -> float:
        """Learning rate of optimizer step ``step`` (0-based)."""
        if step < self.warmup_steps:
            return self.lr * (step + 1) / self.warmup_steps
        decay_from = max(self.warmup_steps, int(self.decay_start * self.planned_steps))
        if step < decay_from:
            return self.lr
        progress = min(1.0, (step - decay_from) / max(1, self.planned_steps - 1 - decay_from))
        return self.min_lr + 0.5 * (self.lr - self.min_lr) * (1.0 + math.cos(math.pi * progress))


def steps_for_budget(budget_minutes: float, seconds_per_step: float) -> int:
    """How many steps of ``seconds_per_step`` fit in ``budget_minutes``."""
    return max(1, int(60.0 * budget_minutes / seconds_per_step))

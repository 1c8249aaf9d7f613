"""The grasp type of the project: a batch of parallel-jaw grasps in the GraspNet-1Billion convention.

* rotation R = [v_A, v_C, v_A x v_C]: x is the approach direction, y the closing direction;
* translation t is the grasp point; the fingertips reach t + depth * v_A;
* width is the opening, height the finger height;
* score = 1.1 - mu_min (mu_min: smallest friction coefficient at which the grasp force-closes),
  0 for a grasp that never force-closes.

A ``GraspSet`` holds N grasps as arrays, because every consumer (labels, NMS, evaluation, the
service) works on whole batches. ``to_graspnet_array`` gives graspnetAPI's 17-float GraspGroup rows.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from model.geometry.frames import canonicalize_closing, make_transform

GRASPNET_ROW_SIZE = 17


@dataclass
class GraspSet:
    translations: np.ndarray  # (N, 3) grasp points t
    rotations: np.ndarray  # (N, 3, 3) columns v_A, v_C, v_A x v_C
    widths: np.ndarray  # (N,)
    depths: np.ndarray  # (N,)
    heights: np.ndarray  # (N,)
    scores: np.ndarray  # (N,)
    object_ids: np.ndarray  # (N,) int, -1 when unknown

    def __post_init__(self) -> None:
        count = len(self.translations)
        self.translations = np.asarray(self.translations, dtype=np.float64).reshape(count, 3)
        self.rotations = np.asarray(self.rotations, dtype=np.float64).reshape(count, 3, 3)
        for name in ("widths", "depths", "heights", "scores"):
            setattr(self, name, np.broadcast_to(np.asarray(getattr(self, name), np.float64), (count,)).copy())
        self.object_ids = np.broadcast_to(np.asarray(self.object_ids, np.int64), (count,)).copy()

    @classmethod
    def empty(cls) -> GraspSet:
        return cls(np.zeros((0, 3)), np.zeros((0, 3, 3)), [], [], [], [], [])

    def __len__(self) -> int:
        return len(self.translations)

    def __getitem__(self, index) -> GraspSet:
        """Select grasps by a boolean mask, an index array or a slice."""
        return GraspSet(**{field.name: getattr(self, field.name)[index] for field in fields(self)})

    @property
    def approaches(self) -> np.ndarray:
        return self.rotations[:, :, 0]

    @property
    def closings(self) -> np.ndarray:
        return self.rotations[:, :, 1]

    @property
    def fingertip_centres(self) -> np.ndarray:
        """Points between the fingertips, t + depth * v_A: where the jaws close."""
        return self.translations + self.depths[:, None] * self.approaches

    def canonical(self) -> GraspSet:
        """The same grasps with v_C . (1, 0, 0) >= 0 (the parallel-jaw symmetry resolved)."""
        result = self[:]
        result.rotations = canonicalize_closing(self.rotations)
        return result

    def transformed(self, transform: np.ndarray) -> GraspSet:
        """The grasps expressed in another frame: ``transform`` maps their frame into it."""
        result = self[:]
        result.rotations = transform[:3, :3] @ self.rotations
        result.translations = self.translations @ transform[:3, :3].T + transform[:3, 3]
        return result

    def poses(self) -> np.ndarray:
        """(N, 4, 4) grasp-frame-to-parent transforms."""
        return make_transform(self.rotations, self.translations)

    def to_graspnet_array(self) -> np.ndarray:
        """(N, 17) rows [score, width, height, depth, R row-major (9), t (3), object_id]."""
        return np.concatenate(
            [
                self.scores[:, None],
                self.widths[:, None],
                self.heights[:, None],
                self.depths[:, None],
                self.rotations.reshape(-1, 9),
                self.translations,
                self.object_ids[:, None].astype(np.float64),
            ],
            axis=1,
        )

    @classmethod
    def from_graspnet_array(cls, rows: np.ndarray) -> GraspSet:
        rows = np.asarray(rows, dtype=np.float64)
        if rows.ndim != 2 or rows.shape[1] != GRASPNET_ROW_SIZE:
            raise ValueError(f"GraspGroup array must be (N, {GRASPNET_ROW_SIZE}), got {rows.shape}")
        return cls(
            translations=rows[:, 13:16],
            rotations=rows[:, 4:13].reshape(-1, 3, 3),
            widths=rows[:, 1],
            depths=rows[:, 3],
            heights=rows[:, 2],
            scores=rows[:, 0],
            object_ids=np.rint(rows[:, 16]).astype(np.int64),
        )

    @classmethod
    def concatenate(cls, sets: list[GraspSet]) -> GraspSet:
        if not sets:
            return cls.empty()
        return cls(**{f.name: np.concatenate([getattr(s, f.name) for s in sets]) for f in fields(cls)})

    def to_arrays(self, prefix: str = "grasp_") -> dict[str, np.ndarray]:
        """Compact float32/int32 arrays for npz storage (see docs/DATA.md)."""
        return {f"{prefix}{f.name}": getattr(self, f.name).astype(np.int32 if f.name == "object_ids" else np.float32) for f in fields(self)}

    @classmethod
    def from_arrays(cls, arrays, prefix: str = "grasp_") -> GraspSet:
        return cls(**{f.name: np.asarray(arrays[f"{prefix}{f.name}"]) for f in fields(cls)})

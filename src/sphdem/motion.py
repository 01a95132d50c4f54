"""Prescribed motions of boundary bodies (the gate)."""
from dataclasses import dataclass

import numpy as np


@dataclass
class LinearLift:
    """A body lifted along +z by `height` at constant speed over `duration`, from `start`:
    offset(t) = height * clip((t - start) / duration, 0, 1) (docs/paper_model.md 1: 0.05 m in 0.05 s)."""

    height: float
    duration: float
    start: float = 0.0

    def offset(self, t: float) -> np.ndarray:
        s = min(1.0, max(0.0, (t - self.start) / self.duration))
        return np.array([0.0, 0.0, self.height * s])

    def velocity(self, t: float) -> np.ndarray:
        moving = self.start <= t < self.start + self.duration
        return np.array([0.0, 0.0, self.height / self.duration if moving else 0.0])

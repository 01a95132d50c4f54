"""Plane walls for the grains: floors, side walls, and finite moving ones (a gate)."""
from dataclasses import dataclass, field

import numpy as np

from .params import WallArrays


@dataclass
class PlaneWalls:
    """W planes: a point, the unit normal towards the grains, and the box in which the contact
    point must lie (infinite for a full plane). A wall may follow a prescribed motion."""

    point_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    lo_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    hi_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    names: list = field(default_factory=list)
    motions: dict = field(default_factory=dict)  # wall index -> motion with offset(t), velocity(t)
    # the wall is the face of a solid (a floor, not a gate or a trap): no water behind it
    solid: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.bool_))

    def __post_init__(self):
        self.point = self.point_ref.copy()
        self.lo = self.lo_ref.copy()
        self.hi = self.hi_ref.copy()
        self.velocity = np.zeros_like(self.point_ref)

    def arrays(self) -> WallArrays:
        """The walls as one bundle for the loops (their current positions)."""
        return WallArrays(self.point, self.normal, self.velocity, self.lo, self.hi)

    def add(self, name, point, normal, lo=None, hi=None, motion=None, solid=False):
        normal = np.asarray(normal, float)
        normal = normal / np.linalg.norm(normal)
        lo = np.full(3, -np.inf) if lo is None else np.asarray(lo, float)
        hi = np.full(3, np.inf) if hi is None else np.asarray(hi, float)
        self.point_ref = np.vstack([self.point_ref, np.asarray(point, float)])
        self.normal = np.vstack([self.normal, normal])
        self.lo_ref = np.vstack([self.lo_ref, lo])
        self.hi_ref = np.vstack([self.hi_ref, hi])
        if motion is not None:
            self.motions[len(self.names)] = motion
        self.solid = np.append(self.solid, bool(solid))
        self.names.append(name)
        self.__post_init__()

    def remove(self, name):
        keep = [i for i, n in enumerate(self.names) if n != name]
        moved = {keep.index(i): m for i, m in self.motions.items() if i in keep}
        self.point_ref, self.normal = self.point_ref[keep], self.normal[keep]
        self.lo_ref, self.hi_ref = self.lo_ref[keep], self.hi_ref[keep]
        self.solid = self.solid[keep]
        self.names = [self.names[i] for i in keep]
        self.motions = moved
        self.__post_init__()

    def move(self, t: float) -> None:
        for w, motion in self.motions.items():
            offset = motion.offset(t)
            self.point[w] = self.point_ref[w] + offset
            self.lo[w] = self.lo_ref[w] + offset
            self.hi[w] = self.hi_ref[w] + offset
            self.velocity[w] = motion.velocity(t)

    def __len__(self):
        return len(self.names)

"""Particle sets as structure-of-arrays.

SPH particles (fluid and boundary) live in one set so that one cell list serves every SPH pair
relation; `kind` tells them apart. Positions and velocities are (N, 3) float64 in 2D as in 3D
(2D runs in the x-z plane with y = 0).
"""
import math
from collections import namedtuple
from dataclasses import dataclass, field, fields

import numpy as np
from numba import njit

FLUID = 0
WALL = 1  # fixed boundary particle
MOVING_WALL = 2  # boundary particle with a prescribed motion (a gate)
BED_WALL = 3  # boundary particle standing for the resting grains of a bed (docs/paper_model.md 4.5)


# ---- bundles: the arrays of a particle set as one argument of the loops ---------------------
#: the SPH particles' arrays (fluid and boundary; `kind` tells them apart); SphParticles.arrays()
FluidArrays = namedtuple("FluidArrays", [
    "pos", "vel", "ghost_vel", "rho", "mass", "kind", "pressure", "viscosity", "shear_rate",
    "stress", "sediment_fraction", "acc", "drho", "pressure_acc", "porosity", "coupling_acc",
    "spin"])
#: a saved time level of the fluid: level n of a two-stage step, or n - 1 of the Verlet scheme
#: (SphParticles.saved_level(): pos_start, vel_prev, rho_prev)
LevelArrays = namedtuple("LevelArrays", ["pos", "vel", "rho"])
#: the grains' arrays; Grains.arrays()
GrainArrays = namedtuple("GrainArrays", [
    "pos", "vel", "omega", "radius", "mass", "inertia", "kind", "force", "torque",
    "external_force", "elastic_energy"])


def take_rows(record, index: np.ndarray) -> None:
    """Replace every array of the dataclass `record` by its rows `index` (integers), C-ordered:
    np.take, 3.5x faster than fancy indexing on the 2D dam break's 23 arrays
    (docs/performance.md, session 18)."""
    for f in fields(record):
        value = getattr(record, f.name)
        if isinstance(value, np.ndarray):
            setattr(record, f.name, np.take(value, index, axis=0))


def take(array: np.ndarray, index: np.ndarray) -> np.ndarray:
    """array's rows `index`, a new array (np.take along the first axis)."""
    return np.take(array, index, axis=0)


def nonzero_rows(flags: np.ndarray) -> np.ndarray:
    """The indices of the nonzero entries of a 1D array, ascending (np.flatnonzero), int64."""
    return np.flatnonzero(flags).astype(np.int64, copy=False)


def full(shape, value, dtype) -> np.ndarray:
    """np.full(shape, value, dtype): a new array for loops to fill or add into."""
    return np.full(shape, value, dtype=dtype)


def stack_rows(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """first's rows, then second's: a new array (np.concatenate along the first axis)."""
    return np.ascontiguousarray(np.concatenate([first, second]))


def flag_values(values: np.ndarray, which: int, equal: bool, flags: np.ndarray) -> None:
    """flags[i] = (values[i] == which) == equal: the particles a rebuild or an outflow keeps
    (coupling/coupler.py, simulation.py)."""
    (np.equal if equal else np.not_equal)(values, which, out=flags)


def mark_rows(flags: np.ndarray, index: np.ndarray) -> None:
    """flags[index] = True."""
    flags[index] = True


def number_rows(out: np.ndarray, index: np.ndarray) -> None:
    """out[index[r]] = r and -1 elsewhere: the rows of a compacted list numbered in `index`'s
    order (dem/wall_contacts.NO_ROW is -1: no row)."""
    out[:] = -1
    out[index] = np.arange(len(index), dtype=out.dtype)


# ---- a grain's volume, mass and inertia (the state holds them per grain) ----------------
@njit(cache=True, inline="always")
def sphere_volume(radius):
    """V = (4/3) pi R^3."""
    return (4.0 / 3.0) * math.pi * radius**3


@njit(cache=True, inline="always")
def sphere_mass(radius, density):
    """m = rho_s V."""
    return density * sphere_volume(radius)


@njit(cache=True, inline="always")
def sphere_inertia(mass, radius):
    """Moment of inertia of a solid sphere, I = m d^2 / 10 = (2/5) m R^2 (paper Eq. 20)."""
    return 0.4 * mass * radius**2



@dataclass
class SphParticles:
    """Persistent per-particle data (saved in checkpoints) and per-step work arrays."""

    pos: np.ndarray
    vel: np.ndarray
    rho: np.ndarray
    mass: np.ndarray
    kind: np.ndarray  # int8: FLUID, WALL, MOVING_WALL, BED_WALL
    pid: np.ndarray  # int64 stable identity across re-sorting and removal
    pos_ref: np.ndarray  # initial position; moving walls follow pos_ref + offset(t)
    sediment_fraction: np.ndarray  # alpha_s (Eq. 17); zero until the coupling supplies it
    vel_prev: np.ndarray  # v and rho one step back, for the Verlet scheme
    rho_prev: np.ndarray
    body: np.ndarray  # int16 index of the moving body a boundary particle belongs to, -1: none
    # the grains' reaction on each fluid particle (an acceleration, Newton's third law), held
    # through a fluid step; persistent because the next step's first wall extrapolation takes
    # it (sph/drivers.wall_state with WALL_BODY_ALL)
    coupling_acc: np.ndarray
    # work arrays, recomputed each step
    pressure: np.ndarray = field(default=None)
    acc: np.ndarray = field(default=None)
    pressure_acc: np.ndarray = field(default=None)  # the pressure part of acc
    drho: np.ndarray = field(default=None)
    ghost_vel: np.ndarray = field(default=None)
    viscosity: np.ndarray = field(default=None)
    shear_rate: np.ndarray = field(default=None)
    stress: np.ndarray = field(default=None)  # xx, yy, zz, xy, xz, yz
    spin: np.ndarray = field(default=None)  # the spin tensor's xy, xz, yz (sph.viscous_operator)
    pos_start: np.ndarray = field(default=None)  # level n inside a two-stage step
    # the fluid volume fraction eps at the particle: 1 unless the averaged coupling sets it
    # before each rates evaluation (then `rho` of a fluid particle is its superficial density
    # eps rho, docs/model.md)
    porosity: np.ndarray = field(default=None)

    PERSISTENT = ("pos", "vel", "rho", "mass", "kind", "pid", "pos_ref", "sediment_fraction",
                  "vel_prev", "rho_prev", "body", "coupling_acc")

    def __post_init__(self):
        self.allocate_work()

    def arrays(self) -> FluidArrays:
        """The arrays as one bundle for the loops (taken anew after the set changes size)."""
        return FluidArrays(self.pos, self.vel, self.ghost_vel, self.rho, self.mass, self.kind,
                           self.pressure, self.viscosity, self.shear_rate, self.stress,
                           self.sediment_fraction, self.acc, self.drho, self.pressure_acc,
                           self.porosity, self.coupling_acc, self.spin)

    def saved_level(self) -> LevelArrays:
        """The saved time level (pos_start, vel_prev, rho_prev) as one bundle."""
        return LevelArrays(self.pos_start, self.vel_prev, self.rho_prev)

    @classmethod
    def from_arrays(cls, pos, vel, rho, mass, kind, body=None):
        n = len(pos)
        body = np.full(n, -1, dtype=np.int16) if body is None else body
        return cls(pos=np.ascontiguousarray(pos, dtype=np.float64),
                   vel=np.ascontiguousarray(vel, dtype=np.float64),
                   rho=np.ascontiguousarray(rho, dtype=np.float64),
                   mass=np.ascontiguousarray(mass, dtype=np.float64),
                   kind=np.ascontiguousarray(kind, dtype=np.int8),
                   pid=np.arange(n, dtype=np.int64),
                   pos_ref=np.array(pos, dtype=np.float64),
                   sediment_fraction=np.zeros(n),
                   vel_prev=np.array(vel, dtype=np.float64),
                   rho_prev=np.array(rho, dtype=np.float64),
                   body=np.ascontiguousarray(body, dtype=np.int16),
                   coupling_acc=np.zeros((n, 3)))

    def allocate_work(self, make=full):
        """The work arrays, zero (eps = 1), made by `make` (a backend's `full`: on a device, in
        its memory)."""
        n = len(self.pos)
        for name, shape in (("pressure", n), ("acc", (n, 3)), ("pressure_acc", (n, 3)),
                            ("drho", n), ("ghost_vel", (n, 3)), ("viscosity", n),
                            ("shear_rate", n), ("stress", (n, 6)), ("spin", (n, 3)),
                            ("pos_start", (n, 3))):
            setattr(self, name, make(shape, 0.0, np.float64))
        self.porosity = make(n, 1.0, np.float64)

    def __len__(self):
        return len(self.pos)

    def reorder(self, order: np.ndarray) -> None:
        """Permute every array (persistent and work) by `order`."""
        take_rows(self, order)

    def remove(self, keep: np.ndarray) -> None:
        """Keep only the particles where the boolean mask `keep` is true."""
        take_rows(self, np.flatnonzero(keep))

    def append(self, other: "SphParticles") -> None:
        """Add the particles of `other` at the end, with new identities after the largest one."""
        start = int(self.pid.max()) + 1 if len(self) else 0
        other.pid = start + np.arange(len(other), dtype=np.int64)
        self.extend(other.persistent_arrays())

    def extend(self, persistent: dict, stack=stack_rows, make=full) -> None:
        """Add particles at the end: `persistent` holds each of PERSISTENT's arrays for them
        (their pids too); `stack` and `make` are a backend's stack_rows and full (on a device,
        the arrays stay in its memory). The work arrays are made anew."""
        for name in self.PERSISTENT:
            setattr(self, name, stack(getattr(self, name), persistent[name]))
        self.allocate_work(make)

    @property
    def fluid(self) -> np.ndarray:
        return self.kind == FLUID

    def persistent_arrays(self) -> dict:
        return {name: getattr(self, name) for name in self.PERSISTENT}

    @classmethod
    def from_persistent(cls, arrays: dict):
        arrays = dict(arrays)
        if "coupling_acc" not in arrays:  # a checkpoint written before the field existed
            arrays["coupling_acc"] = np.zeros((len(arrays["pos"]), 3))
        return cls(**{name: np.ascontiguousarray(arrays[name]) for name in cls.PERSISTENT})


FREE_GRAIN = 0  # integrated
FIXED_GRAIN = 1  # infinite mass: a boundary sphere (still, or moving with a prescribed motion)


@dataclass
class Grains:
    """DEM spheres. In 2D the centres move in the x-z plane and rotate about y only, but masses
    and inertias stay those of spheres (docs/paper_model.md 3)."""

    pos: np.ndarray
    vel: np.ndarray
    omega: np.ndarray  # angular velocity [rad/s]
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray  # I = m d^2 / 10 (Eq. 20)
    kind: np.ndarray  # int8: FREE_GRAIN, FIXED_GRAIN
    pid: np.ndarray  # int64 stable identity
    # work arrays
    force: np.ndarray = field(default=None)
    torque: np.ndarray = field(default=None)
    external_force: np.ndarray = field(default=None)  # added by the caller (the coupling)
    elastic_energy: np.ndarray = field(default=None)  # stored in this grain's contacts

    PERSISTENT = ("pos", "vel", "omega", "radius", "mass", "inertia", "kind", "pid")
    #: the arrays that only host code writes (no loop changes them), so that their host values
    #: are always current, and host code reads them between kernels
    HOST_WRITTEN = ("radius", "mass", "inertia", "kind", "pid")

    def arrays(self) -> GrainArrays:
        """The arrays as one bundle for the loops (taken anew after a re-sort or a restore)."""
        return GrainArrays(self.pos, self.vel, self.omega, self.radius, self.mass, self.inertia,
                           self.kind, self.force, self.torque, self.external_force,
                           self.elastic_energy)

    def __post_init__(self):
        n = len(self.pos)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.external_force = np.zeros((n, 3))
        self.elastic_energy = np.zeros(n)

    @classmethod
    def spheres(cls, pos, radius, density, kind=None, vel=None, omega=None):
        n = len(pos)
        radius = np.ascontiguousarray(radius, dtype=np.float64)
        mass = sphere_mass(radius, density)
        return cls(pos=np.array(pos, dtype=np.float64).reshape(n, 3),
                   vel=np.zeros((n, 3)) if vel is None else np.array(vel, dtype=np.float64),
                   omega=np.zeros((n, 3)) if omega is None else np.array(omega, dtype=np.float64),
                   radius=radius, mass=mass, inertia=sphere_inertia(mass, radius),
                   kind=np.zeros(n, np.int8) if kind is None else np.asarray(kind, np.int8),
                   pid=np.arange(n, dtype=np.int64))

    def __len__(self):
        return len(self.pos)

    @property
    def volume(self) -> np.ndarray:
        return sphere_volume(self.radius)

    def reorder(self, order: np.ndarray, take_array=take) -> None:
        """Permute every array by `order` (on the host): HOST_WRITTEN by np.take, the others by
        take_array (a backend's `take`, so that a device permutes its own copies of them)."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                setattr(self, f.name, take(value, order) if f.name in self.HOST_WRITTEN
                        else take_array(value, order))

    def persistent_arrays(self) -> dict:
        return {name: getattr(self, name) for name in self.PERSISTENT}

    @classmethod
    def from_persistent(cls, arrays: dict):
        return cls(**{name: np.ascontiguousarray(arrays[name]) for name in cls.PERSISTENT})

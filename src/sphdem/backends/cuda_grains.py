"""The grains on the CUDA backend: one GPU thread per grain, over the same laws and grain bodies
as the CPU loops (dem/drivers.py, dem/integrator.py, dem/wall_contacts.py).

What runs where:
- on the device, at every sub-step: the body forces, the grain-grain contacts with their
  tangential history, the wall contacts with theirs, the bonds, both halves of velocity Verlet,
  the sum of the two parts of a step by size class, the checks;
- at a Verlet-list build and at a wall marking (every few tens of sub-steps): the cell sort,
  the slabs, the half list and the springs carried to it, the wall rows, as kernels too
  (backends/cuda_sort.py, backends/cuda_lists.py), and so are the re-sort of the grains in
  memory (every 16th build: `take` of the arrays that loops write, dem/system.py) and the rows
  of a partial pass (the by-size stepper's, the sleepers').

The contact loop differs from the CPU's in one way: the CPU visits the half list's slabs in two
colours so that no two threads write one grain; here every row of the visited slabs runs at
once, and a pair's share of its partner j (and the row grain's own sums) is added with atomics.
The order of the additions is not fixed, so the forces match the CPU's to rounding, not bit for
bit. The pair's geometry and the contact law are the CPU's functions; the few lines that gather
them into the two grains' sums are written for atomics here (the CPU pass keeps its body inside
its loop: docs/architecture.md says why).
"""
import math

import numpy as np

from ..dem.contact import (CONTACT_LAWS, contact_point_velocity, contact_torque,
                           rolling_resistance)
from ..dem.drivers import (bond_pair, energy_shares, grain_body_load, inverse_mass,
                           pair_selected, pair_separation, pair_slip_velocity)
from ..dem.integrator import drift_grain, kick_grain
from ..dem.laws import effective_mass
from ..dem.wall_contacts import NO_ROW, close_wall_contact, finite_plane_contact
from ..dem.params import ALL_PAIRS
from ..dem.sleep import woken_by_pair
from ..state import FIXED_GRAIN
from .device import DeviceMirror, cuda_module, device_body

cuda = cuda_module()

_body_load = device_body(grain_body_load)
_bond = device_body(bond_pair)
_inverse_mass = device_body(inverse_mass)
_selected = device_body(pair_selected)
_separation = device_body(pair_separation)
_slip = device_body(pair_slip_velocity)
_effective_mass = device_body(effective_mass)
_shares = device_body(energy_shares)
_torque = device_body(contact_torque)
_rolling = device_body(rolling_resistance)
_drift = device_body(drift_grain)
_kick = device_body(kick_grain)
_plane_contact = device_body(finite_plane_contact)
_point_velocity = device_body(contact_point_velocity)
_close_wall = device_body(close_wall_contact)
_woken_by_pair = device_body(woken_by_pair)

#: the grains' names of the interface that run kernels (backends/cpu.py documents them)
KERNEL_NAMES = ["grain_body_forces", "grain_clear_forces", "add_grain_contacts",
                "wall_contact_forces", "grain_first_half", "grain_second_half", "first_outside",
                "add_force_parts", "bond_forces", "wake_by_neighbours", "first_moving"]


# ---- kernels ---------------------------------------------------------------------------------
@cuda.jit
def _body_forces_kernel(grains, prm, tallies):
    i = cuda.grid(1)
    if i < grains.pos.shape[0]:
        fx, fy, fz, tx, ty, tz = _body_load(i, grains.vel, grains.omega, grains.mass,
                                            grains.inertia, grains.kind, grains.external_force,
                                            prm)
        grains.force[i, 0] = fx
        grains.force[i, 1] = fy
        grains.force[i, 2] = fz
        grains.torque[i, 0] = tx
        grains.torque[i, 1] = ty
        grains.torque[i, 2] = tz
        grains.elastic_energy[i] = 0.0
        tallies.contacts[i] = 0
        tallies.sliding[i] = 0


@cuda.jit
def _clear_kernel(grains, tallies):
    i = cuda.grid(1)
    if i < grains.pos.shape[0]:
        for a in range(3):
            grains.force[i, a] = 0.0
            grains.torque[i, a] = 0.0
        grains.elastic_energy[i] = 0.0
        tallies.contacts[i] = 0
        tallies.sliding[i] = 0


@cuda.jit(device=True)
def _add_to_grain(grains, tallies, i, fx, fy, fz, tx, ty, tz, energy, touching, slipping):
    """Adds a contact's force, torque, energy and tallies to grain i, atomically (another
    thread may be adding to i too)."""
    cuda.atomic.add(grains.force, (i, 0), fx)
    cuda.atomic.add(grains.force, (i, 1), fy)
    cuda.atomic.add(grains.force, (i, 2), fz)
    cuda.atomic.add(grains.torque, (i, 0), tx)
    cuda.atomic.add(grains.torque, (i, 1), ty)
    cuda.atomic.add(grains.torque, (i, 2), tz)
    cuda.atomic.add(grains.elastic_energy, i, energy)
    cuda.atomic.add(tallies.contacts, i, touching)
    cuda.atomic.add(tallies.sliding, i, slipping)


def _contact_kernel_for(contact_law):
    """The grain-grain contact kernel compiled for one contact law: thread a takes row
    slabs.grains[a] of the half list (drivers.grain_contact_pass has the CPU's form)."""
    law = device_body(contact_law)

    @cuda.jit
    def contact_kernel(slabs, grains, rows, box, dt, prm, tallies, selection):
        a = cuda.grid(1) + slabs.start[0]
        if a >= slabs.start[slabs.start.shape[0] - 1]:
            return
        pos, vel, omega, radius, mass, inertia, kind = (grains.pos, grains.vel, grains.omega,
                                                        grains.radius, grains.mass,
                                                        grains.inertia, grains.kind)
        table, shear, active = rows.table, rows.shear, rows.active
        i = slabs.grains[a]
        fixed_i = kind[i] == FIXED_GRAIN
        inv_i = _inverse_mass(mass[i], kind[i])
        r_i = radius[i]
        fx = fy = fz = 0.0
        tx = ty = tz = 0.0
        e_i = 0.0
        touching = 0
        slipping = 0
        for k in range(rows.counts[i]):
            j = table[i, k]
            fixed_j = kind[j] == FIXED_GRAIN
            if (fixed_i and fixed_j) or not _selected(selection, i, j):
                continue
            dx, dy, dz = _separation(i, j, pos, box)
            reach = r_i + radius[j]
            dist2 = dx * dx + dy * dy + dz * dz
            if dist2 >= reach * reach or dist2 == 0.0:
                active[i, k] = 0  # an open contact forgets its history
                continue
            dist = math.sqrt(dist2)
            if not active[i, k]:
                active[i, k] = 1
                shear[i, k, 0] = 0.0
                shear[i, k, 1] = 0.0
                shear[i, k, 2] = 0.0
            nx = dx / dist
            ny = dy / dist
            nz = dz / dist
            r_j = radius[j]
            rvx, rvy, rvz = _slip(i, j, nx, ny, nz, vel, omega, radius)
            m_eff = _effective_mass(inv_i, _inverse_mass(mass[j], kind[j]))
            rolling_radius = r_i * r_j / (r_i + r_j)  # R*
            cfx, cfy, cfz, sx, sy, sz, fn, e_pair, slides = law(
                nx, ny, nz, reach - dist, rvx, rvy, rvz, shear[i, k, 0], shear[i, k, 1],
                shear[i, k, 2], dt, m_eff, rolling_radius, False, prm)
            shear[i, k, 0] = sx
            shear[i, k, 1] = sy
            shear[i, k, 2] = sz
            ftx = cfx - fn * nx
            fty = cfy - fn * ny
            ftz = cfz - fn * nz
            e_share_i, e_share_j = _shares(e_pair, fixed_i, fixed_j)
            if not fixed_i:
                touching += 1
                slipping += slides
                fx += cfx
                fy += cfy
                fz += cfz
                ctx, cty, ctz = _torque(r_i, nx, ny, nz, ftx, fty, ftz)
                rtx, rty, rtz = _rolling(omega[i, 0] - omega[j, 0], omega[i, 1] - omega[j, 1],
                                         omega[i, 2] - omega[j, 2], fn, rolling_radius,
                                         inertia[i], dt, prm)
                tx += ctx + rtx
                ty += cty + rty
                tz += ctz + rtz
                e_i += e_share_i
            if not fixed_j:
                # j sees the normal -n and the force -F: (-R_j (-n)) x (-F_t) = -R_j n x F_t
                ctx, cty, ctz = _torque(r_j, nx, ny, nz, ftx, fty, ftz)
                rtx, rty, rtz = _rolling(omega[j, 0] - omega[i, 0], omega[j, 1] - omega[i, 1],
                                         omega[j, 2] - omega[i, 2], fn, rolling_radius,
                                         inertia[j], dt, prm)
                _add_to_grain(grains, tallies, j, -cfx, -cfy, -cfz, ctx + rtx, cty + rty,
                              ctz + rtz, e_share_j, 1, slides)
        if not fixed_i:
            _add_to_grain(grains, tallies, i, fx, fy, fz, tx, ty, tz, e_i, touching, slipping)

    return contact_kernel


def _wall_kernel_for(contact_law):
    """The wall contact kernel compiled for one contact law: thread i takes grain i's walls
    (wall_contacts.wall_contact_pass has the CPU's form); only thread i writes grain i."""
    law = device_body(contact_law)

    @cuda.jit
    def wall_kernel(grains, walls, wall_rows, last_contact_duration, dt, prm, tallies,
                    selection):
        i = cuda.grid(1)
        if i >= grains.pos.shape[0]:
            return
        row = wall_rows.row[i]
        if row == NO_ROW or grains.kind[i] == FIXED_GRAIN:
            return
        if selection.wanted != ALL_PAIRS and selection.step_class[i] != selection.wanted:
            return
        pos, vel, omega = grains.pos, grains.vel, grains.omega
        wall_shear, wall_contact_age = wall_rows.shear, wall_rows.age
        r_i = grains.radius[i]
        for w in range(walls.point.shape[0]):
            if not wall_rows.near[row, w]:
                continue
            nx, ny, nz, overlap = _plane_contact(pos[i, 0], pos[i, 1], pos[i, 2], r_i,
                                                 walls.point[w], walls.normal[w], walls.lo[w],
                                                 walls.hi[w])
            if overlap <= 0.0 or overlap >= 2.0 * r_i:
                _close_wall(i, row, w, wall_shear, wall_contact_age, last_contact_duration)
                continue
            wall_contact_age[row, w] += dt
            tallies.contacts[i] += 1
            rvx, rvy, rvz = _point_velocity(
                nx, ny, nz, vel[i, 0] - walls.velocity[w, 0], vel[i, 1] - walls.velocity[w, 1],
                vel[i, 2] - walls.velocity[w, 2], r_i * omega[i, 0], r_i * omega[i, 1],
                r_i * omega[i, 2])
            cfx, cfy, cfz, sx, sy, sz, fn, e_pair, slides = law(
                nx, ny, nz, overlap, rvx, rvy, rvz, wall_shear[row, w, 0], wall_shear[row, w, 1],
                wall_shear[row, w, 2], dt, grains.mass[i], r_i, True, prm)
            wall_shear[row, w, 0] = sx
            wall_shear[row, w, 1] = sy
            wall_shear[row, w, 2] = sz
            tallies.sliding[i] += slides
            grains.force[i, 0] += cfx
            grains.force[i, 1] += cfy
            grains.force[i, 2] += cfz
            ctx, cty, ctz = _torque(r_i, nx, ny, nz, cfx - fn * nx, cfy - fn * ny,
                                    cfz - fn * nz)
            rtx, rty, rtz = _rolling(omega[i, 0], omega[i, 1], omega[i, 2], fn, r_i,
                                     grains.inertia[i], dt, prm)
            grains.torque[i, 0] += ctx + rtx
            grains.torque[i, 1] += cty + rty
            grains.torque[i, 2] += ctz + rtz
            grains.elastic_energy[i] += e_pair

    return wall_kernel


#: contact law -> its kernels (the CPU's GRAIN_PASSES and WALL_PASSES, one per law)
CONTACT_KERNELS = {law: _contact_kernel_for(law) for law in CONTACT_LAWS.values()}
WALL_KERNELS = {law: _wall_kernel_for(law) for law in CONTACT_LAWS.values()}


@cuda.jit
def _first_half_kernel(grains, kick_dt, dt, prm, domain_lo, box, largest):
    """Kick and drift grain i; largest[0] = the largest speed (atomic max)."""
    i = cuda.grid(1)
    if i < grains.pos.shape[0] and grains.kind[i] != FIXED_GRAIN:
        speed = _drift(i, grains.pos, grains.vel, grains.omega, grains.mass, grains.inertia,
                       grains.force, grains.torque, kick_dt, dt, prm, domain_lo, box)
        cuda.atomic.max(largest, 0, speed)


@cuda.jit
def _second_half_kernel(grains, dt, prm):
    i = cuda.grid(1)
    if i < grains.pos.shape[0] and grains.kind[i] != FIXED_GRAIN:
        _kick(i, grains.vel, grains.omega, grains.mass, grains.inertia, grains.force,
              grains.torque, 0.5 * dt, prm)


@cuda.jit
def _bond_kernel(grains, bonds, index_of_pid, box, dt, prm, broken_tension):
    """Grain i's bonds (dem/drivers.bond_forces has the CPU's form): each end of a bond
    evaluates it in its own row, so only thread i writes grain i."""
    i = cuda.grid(1)
    if i >= grains.pos.shape[0]:
        return
    for b in range(bonds.partner.shape[1]):
        if bonds.partner[i, b] < 0 or not bonds.intact[i, b]:
            continue
        (broken, tension, sx, sy, sz, fx, fy, fz, tx, ty, tz, e_bond) = _bond(
            i, index_of_pid[bonds.partner[i, b]], bonds.length[i, b], bonds.shear[i, b, 0],
            bonds.shear[i, b, 1], bonds.shear[i, b, 2], grains.pos, grains.vel, grains.omega,
            grains.radius, grains.mass, grains.kind, box, dt, prm)
        if broken:
            bonds.intact[i, b] = False
            broken_tension[i] = tension
            continue
        bonds.shear[i, b, 0] = sx
        bonds.shear[i, b, 1] = sy
        bonds.shear[i, b, 2] = sz
        if grains.kind[i] == FIXED_GRAIN:
            continue
        grains.force[i, 0] += fx
        grains.force[i, 1] += fy
        grains.force[i, 2] += fz
        grains.torque[i, 0] += tx
        grains.torque[i, 1] += ty
        grains.torque[i, 2] += tz
        grains.elastic_energy[i] += e_bond


@cuda.jit
def _force_parts_kernel(slow, fast, total):
    i = cuda.grid(1)
    if i < total.energy.shape[0]:
        for a in range(3):
            total.force[i, a] = slow.force[i, a] + fast.force[i, a]
            total.torque[i, a] = slow.torque[i, a] + fast.torque[i, a]
        total.energy[i] = slow.energy[i] + fast.energy[i]
        total.contacts[i] = slow.contacts[i] + fast.contacts[i]
        total.sliding[i] = slow.sliding[i] + fast.sliding[i]


@cuda.jit
def _moving_kernel(vel, omega, first):
    i = cuda.grid(1)
    if i < vel.shape[0]:
        for a in range(3):
            if vel[i, a] != 0.0 or omega[i, a] != 0.0:
                cuda.atomic.min(first, 0, i)


@cuda.jit
def _outside_kernel(pos, lo, hi, first):
    i = cuda.grid(1)
    if i < pos.shape[0]:
        for a in range(3):
            if pos[i, a] < lo[a] or pos[i, a] > hi[a]:
                cuda.atomic.min(first, 0, i)


# ---- the interface -----------------------------------------------------------------------------
def _sums(grains, tallies):
    """The arrays a force pass adds to."""
    return (grains.force, grains.torque, grains.elastic_energy, tallies.contacts,
            tallies.sliding)


@cuda.jit
def _wake_kernel(slab_grains, rows, grains, asleep, wake_speed, woken, any_woken):
    """Row slab_grains[a]: each of its pairs' sleepers that woken_by_pair wakes is marked
    (dem/sleep.wake_by_neighbours, the CPU's loop)."""
    a = cuda.grid(1)
    if a >= slab_grains.shape[0]:
        return
    i = slab_grains[a]
    for k in range(rows.counts[i]):
        sleeper = _woken_by_pair(i, rows.table[i, k], grains, asleep, wake_speed)
        if sleeper >= 0:
            woken[sleeper] = 1
            any_woken[0] = 1


class GrainKernels:
    """The grains' kernel functions (KERNEL_NAMES), with the CPU backend's parameters, over one
    DeviceMirror (the fluid's, backends/cuda.py: the phases share the state's device copies)."""

    def __init__(self, mirror: DeviceMirror):
        self.mirror = mirror

    def grain_body_forces(self, grains, prm, tallies):
        self.mirror.run(_body_forces_kernel, grains.pos.shape[0], (grains, prm, tallies),
                        _sums(grains, tallies))

    def grain_clear_forces(self, grains, tallies):
        self.mirror.run(_clear_kernel, grains.pos.shape[0], (grains, tallies),
                        _sums(grains, tallies))

    def add_grain_contacts(self, grains, slabs, rows, box, dt, prm, contact_law, tallies,
                           selection):
        order = slabs.order()
        visited = int(order.start[-1] - order.start[0])
        if visited > 0:
            self.mirror.run(CONTACT_KERNELS[contact_law], visited,
                            (order, grains, rows, box, dt, prm, tallies, selection),
                            _sums(grains, tallies) + (rows.shear, rows.active))

    def wall_contact_forces(self, grains, walls, wall_rows, last_contact_duration, dt, prm,
                            contact_law, tallies, selection):
        # the walls move on the host (dem/walls.py): their few numbers go down at every call
        fresh_walls = self.mirror.fresh(walls)
        self.mirror.run(WALL_KERNELS[contact_law], grains.pos.shape[0],
                        (grains, fresh_walls, wall_rows, last_contact_duration, dt, prm, tallies,
                         selection),
                        _sums(grains, tallies) + (wall_rows.shear, wall_rows.age,
                                                  last_contact_duration))

    def grain_first_half(self, grains, kick_dt, dt, prm, domain_lo, box):
        largest = self.mirror.reduced(_first_half_kernel, grains.pos.shape[0],
                                      (grains, kick_dt, dt, prm, domain_lo, box), np.zeros(1))
        self.mirror.wrote(grains.pos, grains.vel, grains.omega)
        return float(largest[0])

    def grain_second_half(self, grains, dt, prm):
        self.mirror.run(_second_half_kernel, grains.pos.shape[0], (grains, dt, prm),
                        (grains.vel, grains.omega))

    def bond_forces(self, grains, bonds, index_of_pid, box, dt, prm, broken_tension):
        self.mirror.run(_bond_kernel, grains.pos.shape[0],
                        (grains, bonds, index_of_pid, box, dt, prm, broken_tension),
                        (grains.force, grains.torque, grains.elastic_energy, bonds.intact,
                         bonds.shear, broken_tension))

    def add_force_parts(self, slow, fast, total):
        self.mirror.run(_force_parts_kernel, total.energy.shape[0], (slow, fast, total),
                        tuple(total))

    def wake_by_neighbours(self, slab_grains, rows, grains, asleep, wake_speed, woken):
        """As the CPU's; the marks stay on the device (wake_marked, backends/cuda_sleep.py,
        wakes the grains they mark and clears them there)."""
        any_woken = self.mirror.reduced(_wake_kernel, slab_grains.shape[0],
                                        (slab_grains, rows, grains, asleep, wake_speed, woken),
                                        np.zeros(1, dtype=np.int32))
        self.mirror.wrote(woken)
        return bool(any_woken[0])

    def first_outside(self, pos, lo, hi):
        return self.mirror.first_index(_outside_kernel, pos.shape[0], (pos, lo, hi))

    def first_moving(self, vel, omega):
        return self.mirror.first_index(_moving_kernel, vel.shape[0], (vel, omega))

"""Loops over grains and their contacts (the laws are in laws.py and contact.py).

Contacts use a half Verlet list: each pair is listed, and its tangential history kept, once; the
force loop adds +F to one grain and -F to the other, race-free because it visits the list's
slabs in two colours (contacts.py). Bonds keep a row per grain; the walls' contacts are in
wall_contacts.py.
"""
import math

import numpy as np
from numba import njit, prange

from ..neighbors import separation
from ..state import FIXED_GRAIN
from .contact import (contact_point_velocity, contact_torque, hertz_mindlin,
                      linear_spring_dashpot, normal_dashpot, rolling_resistance)
from .contacts import in_two_colours
from .laws import bond_breaks, effective_mass
from .params import ALL_PAIRS, PairSelection

#: the selection of a single-rate pass: every pair
EVERY_PAIR = PairSelection(np.zeros(0, dtype=np.int8), ALL_PAIRS)


@njit(cache=True, inline="always")
def inverse_mass(mass, kind):
    return 0.0 if kind == FIXED_GRAIN else 1.0 / mass


@njit(cache=True, inline="always")
def pair_separation(i, j, pos, box):
    """x_i - x_j, with the minimum image along periodic axes."""
    return separation(pos, i, pos, j, box)


@njit(cache=True, inline="always")
def pair_slip_velocity(i, j, nx, ny, nz, vel, omega, radius):
    """Velocity of i's contact point relative to j's, for the normal n from j to i."""
    r_i = radius[i]
    r_j = radius[j]
    return contact_point_velocity(
        nx, ny, nz, vel[i, 0] - vel[j, 0], vel[i, 1] - vel[j, 1], vel[i, 2] - vel[j, 2],
        r_i * omega[i, 0] + r_j * omega[j, 0], r_i * omega[i, 1] + r_j * omega[j, 1],
        r_i * omega[i, 2] + r_j * omega[j, 2])


@njit(cache=True, inline="always")
def grain_body_load(i, vel, omega, mass, inertia, kind, external_force, prm):
    """The body force and torque on grain i (the loops store them): F = m (g - c v) + F_ext and
    T = -c I w, c the builder's global damping; zero on a fixed grain. Returns (fx, fy, fz,
    tx, ty, tz)."""
    if kind[i] == FIXED_GRAIN:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    m_i = mass[i]
    damp_spin = prm.global_damping * inertia[i]
    return (m_i * (prm.gx - prm.global_damping * vel[i, 0]) + external_force[i, 0],
            m_i * (prm.gy - prm.global_damping * vel[i, 1]) + external_force[i, 1],
            m_i * (prm.gz - prm.global_damping * vel[i, 2]) + external_force[i, 2],
            -damp_spin * omega[i, 0], -damp_spin * omega[i, 1], -damp_spin * omega[i, 2])


@njit(cache=True, parallel=True)
def body_forces(grains, prm, tallies):
    """Overwrites force and torque with the body forces (grain_body_load: gravity, external,
    the builder's damping of translation and spin) and zeroes energy, contacts and sliding,
    before the contact passes add to them; fixed grains get zero."""
    pos, vel, omega, mass, inertia, kind = (grains.pos, grains.vel, grains.omega, grains.mass,
                                            grains.inertia, grains.kind)
    external_force, force, torque = grains.external_force, grains.force, grains.torque
    energy, contacts, sliding = grains.elastic_energy, tallies.contacts, tallies.sliding
    for i in prange(pos.shape[0]):
        fx, fy, fz, tx, ty, tz = grain_body_load(i, vel, omega, mass, inertia, kind,
                                                 external_force, prm)
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        torque[i, 0] = tx
        torque[i, 1] = ty
        torque[i, 2] = tz
        energy[i] = 0.0
        contacts[i] = 0
        sliding[i] = 0


@njit(cache=True, parallel=True)
def clear_forces(grains, tallies):
    """Zeroes force, torque, energy, contacts and sliding: the fast part of a step by size class
    (substeps.py) has no body force."""
    force, torque, energy = grains.force, grains.torque, grains.elastic_energy
    # unpacked before the loop: a store through tallies.contacts[i] inside prange was lost
    contacts, sliding = tallies.contacts, tallies.sliding
    for i in prange(force.shape[0]):
        for a in range(3):
            force[i, a] = 0.0
            torque[i, a] = 0.0
        energy[i] = 0.0
        contacts[i] = 0
        sliding[i] = 0


def add_force_parts(slow, fast, total) -> None:
    """total = slow + fast, field by field (params.ForceSums): the grains' forces, energy and
    tallies from the two parts of a step by size class (substeps.BySize)."""
    for a, b, out in zip(slow, fast, total):
        np.add(a, b, out=out)


def shift_external_force(force, old_external, new_external) -> None:
    """force += new_external - old_external: a new fluid force swapped into forces that already
    hold the old one with their contacts (system.set_external_force)."""
    force += new_external - old_external


def set_rows(target, source) -> None:
    """target[:] = source (the grains' external force, from the coupling's)."""
    target[:] = source


@njit(cache=True, inline="always")
def pair_selected(selection, i, j):
    """The pair (i, j) belongs to the pass: every pair, or those of the wanted step class (the
    finer of the two grains' classes)."""
    if selection.wanted == ALL_PAIRS:
        return True
    step_class = selection.step_class
    return max(step_class[i], step_class[j]) == selection.wanted


@njit(cache=True, inline="always")
def energy_shares(e_pair, fixed_i, fixed_j):
    """The pair's elastic energy split between its grains: half each, all of it to the free one
    when the other is fixed (a fixed grain stores no energy of its own)."""
    if fixed_j:
        return e_pair, 0.0
    if fixed_i:
        return 0.0, e_pair
    return 0.5 * e_pair, 0.5 * e_pair


@njit(inline="always")
def grain_contact_pass(colour, slabs, grains, rows, box, dt, prm, contact_law, tallies, selection):
    """Adds every grain-grain contact of the slabs (params.SlabOrder) of one colour (slab =
    colour + 2q) to both grains of the pair: +F to the row's grain i, -F to its partner j (which
    lies in i's slab or the next, so two slabs of one colour never write one grain), F by
    `contact_law` (one of contact.CONTACT_LAWS: the loop is compiled for it). active[i, k] marks
    the list entries whose spring holds a value: the springs of entries that do not touch are
    never read (the list is mostly such entries). rows: ContactRows; tallies: ContactTallies;
    selection: PairSelection (the pairs of other classes are skipped, their springs untouched).
    Inlined into one parallel loop per contact law (GRAIN_PASSES), where the law is a constant
    and is inlined too."""
    pos, vel, omega, radius, mass, inertia, kind = (grains.pos, grains.vel, grains.omega,
                                                    grains.radius, grains.mass, grains.inertia,
                                                    grains.kind)
    force, torque, energy = grains.force, grains.torque, grains.elastic_energy
    table, counts, shear, active = rows.table, rows.counts, rows.shear, rows.active
    contacts, sliding = tallies.contacts, tallies.sliding
    slab_grains, slab_start = slabs.grains, slabs.start
    n_slabs = slab_start.shape[0] - 1
    for q in prange((n_slabs - colour + 1) // 2):
        slab = colour + 2 * q
        for a in range(slab_start[slab], slab_start[slab + 1]):
            i = slab_grains[a]
            fixed_i = kind[i] == FIXED_GRAIN
            inv_i = inverse_mass(mass[i], kind[i])
            r_i = radius[i]
            fx = fy = fz = 0.0
            tx = ty = tz = 0.0
            e_i = 0.0
            touching = 0
            slipping = 0
            for k in range(counts[i]):
                j = table[i, k]
                fixed_j = kind[j] == FIXED_GRAIN
                if (fixed_i and fixed_j) or not pair_selected(selection, i, j):
                    continue
                dx, dy, dz = pair_separation(i, j, pos, box)
                reach = r_i + radius[j]
                dist2 = dx * dx + dy * dy + dz * dz
                if dist2 >= reach * reach or dist2 == 0.0:
                    active[i, k] = 0  # an open contact forgets its history
                    continue
                dist = math.sqrt(dist2)
                overlap = reach - dist
                if not active[i, k]:
                    active[i, k] = 1
                    shear[i, k, 0] = 0.0
                    shear[i, k, 1] = 0.0
                    shear[i, k, 2] = 0.0
                nx = dx / dist
                ny = dy / dist
                nz = dz / dist
                r_j = radius[j]
                rvx, rvy, rvz = pair_slip_velocity(i, j, nx, ny, nz, vel, omega, radius)
                m_eff = effective_mass(inv_i, inverse_mass(mass[j], kind[j]))
                rolling_radius = r_i * r_j / (r_i + r_j)  # R*
                cfx, cfy, cfz, sx, sy, sz, fn, e_pair, slides = contact_law(
                    nx, ny, nz, overlap, rvx, rvy, rvz, shear[i, k, 0], shear[i, k, 1],
                    shear[i, k, 2], dt, m_eff, rolling_radius, False, prm)
                shear[i, k, 0] = sx
                shear[i, k, 1] = sy
                shear[i, k, 2] = sz
                # the tangential part, whose lever arm turns both grains the same way
                ftx = cfx - fn * nx
                fty = cfy - fn * ny
                ftz = cfz - fn * nz
                e_share_i, e_share_j = energy_shares(e_pair, fixed_i, fixed_j)
                if not fixed_i:
                    touching += 1
                    slipping += slides
                    fx += cfx
                    fy += cfy
                    fz += cfz
                    ctx, cty, ctz = contact_torque(r_i, nx, ny, nz, ftx, fty, ftz)
                    rtx, rty, rtz = rolling_resistance(
                        omega[i, 0] - omega[j, 0], omega[i, 1] - omega[j, 1],
                        omega[i, 2] - omega[j, 2], fn, rolling_radius, inertia[i], dt, prm)
                    tx += ctx + rtx
                    ty += cty + rty
                    tz += ctz + rtz
                    e_i += e_share_i
                if not fixed_j:
                    # j sees the normal -n and the force -F: (-R_j (-n)) x (-F_t) = -R_j n x F_t
                    ctx, cty, ctz = contact_torque(r_j, nx, ny, nz, ftx, fty, ftz)
                    rtx, rty, rtz = rolling_resistance(
                        omega[j, 0] - omega[i, 0], omega[j, 1] - omega[i, 1],
                        omega[j, 2] - omega[i, 2], fn, rolling_radius, inertia[j], dt, prm)
                    force[j, 0] -= cfx
                    force[j, 1] -= cfy
                    force[j, 2] -= cfz
                    torque[j, 0] += ctx + rtx
                    torque[j, 1] += cty + rty
                    torque[j, 2] += ctz + rtz
                    energy[j] += e_share_j
                    contacts[j] += 1
                    sliding[j] += slides
            if not fixed_i:
                force[i, 0] += fx
                force[i, 1] += fy
                force[i, 2] += fz
                torque[i, 0] += tx
                torque[i, 1] += ty
                torque[i, 2] += tz
                energy[i] += e_i
                contacts[i] += touching
                sliding[i] += slipping


@njit(cache=True, parallel=True)
def linear_contact_pass(colour, slabs, grains, rows, box, dt, prm, tallies, selection):
    """grain_contact_pass compiled for the linear spring-dashpot."""
    grain_contact_pass(colour, slabs, grains, rows, box, dt, prm, linear_spring_dashpot, tallies,
                       selection)


@njit(cache=True, parallel=True)
def hertz_mindlin_contact_pass(colour, slabs, grains, rows, box, dt, prm, tallies, selection):
    """grain_contact_pass compiled for Hertz-Mindlin."""
    grain_contact_pass(colour, slabs, grains, rows, box, dt, prm, hertz_mindlin, tallies,
                       selection)


#: contact law -> the contact pass compiled for it. A law handed to a parallel loop as an
#: argument is called, not inlined: the 2D 50k bed's forces took 10% longer that way (session
#: 10, docs/performance.md), so each law gets its pass here (and its wall pass in
#: wall_contacts.py); test_every_contact_law_has_its_passes holds the tables complete
GRAIN_PASSES = {linear_spring_dashpot: linear_contact_pass,
                hertz_mindlin: hertz_mindlin_contact_pass}


def add_grain_contacts(grains, slabs, rows, box, dt, prm, contact_law, tallies, selection):
    """Adds the contacts of `selection` (PairSelection) in the rows of `slabs` (a SlabLayout: the
    list's own, or the part of it that holds the fine pairs), colour 0 then colour 1."""
    in_two_colours(GRAIN_PASSES[contact_law], slabs, grains, rows, box, dt, prm, tallies,
                   selection)


@njit(cache=True, inline="always")
def bond_pair(i, j, length, sx, sy, sz, pos, vel, omega, radius, mass, kind, box, dt, prm):
    """One bond of grain i to grain j (rest length `length`, shear spring s carried from the
    last step): a linear normal spring K_b (d - L) and a shear spring k_b s, with the contact's
    normal dashpot, in parallel with the contact. The spring s is rotated into the tangent
    plane and stretched by v_t dt; the bond breaks when the tension or the shear force passes
    its strength (laws.bond_breaks). Returns (broken, tension, sx, sy, sz, fx, fy, fz, tx, ty,
    tz, energy): the force, torque and energy on i (zero once broken), the new spring."""
    dx, dy, dz = pair_separation(i, j, pos, box)
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    nx = dx / dist
    ny = dy / dist
    nz = dz / dist
    rvx, rvy, rvz = pair_slip_velocity(i, j, nx, ny, nz, vel, omega, radius)
    vn = rvx * nx + rvy * ny + rvz * nz
    tension = prm.bond_normal_stiffness * (dist - length)
    inv_i = inverse_mass(mass[i], kind[i])
    inv_j = inverse_mass(mass[j], kind[j])
    m_eff = effective_mass(inv_i, inv_j) if inv_i + inv_j > 0.0 else mass[i]
    fn = -tension - normal_dashpot(m_eff, prm) * vn
    sn = sx * nx + sy * ny + sz * nz
    sx += (rvx - vn * nx) * dt - sn * nx
    sy += (rvy - vn * ny) * dt - sn * ny
    sz += (rvz - vn * nz) * dt - sn * nz
    kb = prm.bond_shear_stiffness
    shear_force = kb * math.sqrt(sx * sx + sy * sy + sz * sz)
    if bond_breaks(tension, shear_force, prm.bond_normal_strength, prm.bond_shear_strength):
        return True, tension, sx, sy, sz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    ctx, cty, ctz = contact_torque(radius[i], nx, ny, nz, -kb * sx, -kb * sy, -kb * sz)
    energy = 0.25 * (tension * tension / prm.bond_normal_stiffness
                     + shear_force * shear_force / kb)
    return (False, tension, sx, sy, sz, fn * nx - kb * sx, fn * ny - kb * sy, fn * nz - kb * sz,
            ctx, cty, ctz, energy)


@njit(cache=True, parallel=True)
def bond_forces(grains, bonds, index_of_pid, box, dt, prm, broken_tension):
    """Adds the bond forces (bond_pair) and breaks every bond loaded past its strength, for
    good.

    Every row is evaluated, fixed grains' too, so both ends of a bond take the same decision;
    broken_tension[i] records the tension at which i's last bond broke (for the tests).
    bonds: BondRows."""
    pos, vel, omega, radius, mass, kind = (grains.pos, grains.vel, grains.omega, grains.radius,
                                           grains.mass, grains.kind)
    force, torque, energy = grains.force, grains.torque, grains.elastic_energy
    bond_partner, bond_length = bonds.partner, bonds.length
    bond_intact, bond_shear = bonds.intact, bonds.shear
    for i in prange(pos.shape[0]):
        for b in range(bond_partner.shape[1]):
            if bond_partner[i, b] < 0 or not bond_intact[i, b]:
                continue
            j = index_of_pid[bond_partner[i, b]]
            (broken, tension, sx, sy, sz, fx, fy, fz, tx, ty, tz, e_bond) = bond_pair(
                i, j, bond_length[i, b], bond_shear[i, b, 0], bond_shear[i, b, 1],
                bond_shear[i, b, 2], pos, vel, omega, radius, mass, kind, box, dt, prm)
            if broken:
                bond_intact[i, b] = False
                broken_tension[i] = tension
                continue
            bond_shear[i, b, 0] = sx
            bond_shear[i, b, 1] = sy
            bond_shear[i, b, 2] = sz
            if kind[i] == FIXED_GRAIN:
                continue
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            torque[i, 0] += tx
            torque[i, 1] += ty
            torque[i, 2] += tz
            energy[i] += e_bond

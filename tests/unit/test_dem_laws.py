"""DEM laws and contact detection: each checked against its formula or a brute-force oracle."""
import math

import numpy as np
import pytest

from sphdem.dem.laws import (analytic_restitution, contact_duration, coulomb_scale,
                             critical_time_step, dashpot_coefficient,
                             restitution_damping_factor)
from sphdem.case.records import DemParams
from sphdem.dem.system import GrainSystem
from sphdem.dem.walls import PlaneWalls
from sphdem.neighbors import brute_force_pairs
from sphdem.state import Grains, sphere_inertia, sphere_mass


def params(dim=3, **kw):
    base = dict(normal_stiffness=1000.0, tangential_stiffness=1000.0,
                damping_factor=restitution_damping_factor(0.5), fixed_dashpot=-1.0,
                tangential_damping_ratio=1.0, friction=0.6, rolling_friction=0.0,
                limit_damping=0, rotation=1, dim=dim, gx=0.0, gy=0.0, gz=0.0,
                global_damping=0.0, bond_normal_stiffness=1e3, bond_shear_stiffness=1e3,
                bond_normal_strength=1.0, bond_shear_strength=1.0)
    base.update(kw)
    return DemParams(**base)


@pytest.mark.parametrize("e", [0.1, 0.3, 0.6, 0.9, 0.999])
def test_restitution_inverse(e):
    m, k = 2.0e-6, 1000.0
    gamma = dashpot_coefficient(restitution_damping_factor(e), m, k)
    assert analytic_restitution(m, k, gamma) == pytest.approx(e, rel=1e-12)


def test_critical_step_is_0p4_contact_time_undamped():
    m, k = 3.0e-6, 500.0
    assert critical_time_step(m, k) == pytest.approx(0.4 * contact_duration(m, k, 0.0), rel=1e-12)


def test_sphere_inertia_is_m_d2_over_10():
    r = 0.4e-3
    m = sphere_mass(r, 2650.0)
    assert m == pytest.approx(2650.0 * math.pi * (2 * r) ** 3 / 6)
    assert sphere_inertia(m, r) == pytest.approx(m * (2 * r) ** 2 / 10)


def test_coulomb_cap():
    assert coulomb_scale(0.5, 1.0, 0.6) == 1.0
    assert coulomb_scale(2.0, 1.0, 0.6) == pytest.approx(0.3)


def random_packing(dim, n, rng, radius=0.5e-3, spread=0.3):
    size = (n ** (1 / dim)) * 2.2 * radius
    pos = rng.uniform(0, size, (n, 3))
    if dim == 2:
        pos[:, 1] = 0.0
    radii = radius * rng.uniform(1 - spread, 1 + spread, n)
    return Grains.spheres(pos, radii, 2650.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_contact_detection_equals_brute_force(dim):
    rng = np.random.default_rng(7)
    grains = random_packing(dim, 400, rng)
    system = GrainSystem(grains, params(dim), PlaneWalls(), 1e-7, skin=0.2e-3)
    system.prepare()
    g = system.grains
    # the (half) Verlet list holds exactly the pairs closer than the list cutoff, each once
    c = system.contacts
    listed = [(i, int(c.table[i, k])) for i in range(len(g)) for k in range(c.counts[i])]
    assert len({frozenset(pair) for pair in listed}) == len(listed)
    both_ways = set(listed) | {(j, i) for i, j in listed}
    assert both_ways == brute_force_pairs(g.pos, system.cutoff, np.zeros(3))
    # a row names partners only in its own slab or the next (the race-free colouring)
    slab_of = c.slabs.slab_of
    following = (slab_of + 1) % c.slabs.count if c.slabs.wrap else slab_of + 1
    assert c.slabs.count > 2
    assert all(slab_of[j] in (slab_of[i], following[i]) for i, j in listed)
    # and the force loop touches exactly the overlapping pairs
    d = np.linalg.norm(g.pos[:, None] - g.pos[None], axis=-1)
    overlap = (d < g.radius[:, None] + g.radius[None]) & ~np.eye(len(g), dtype=bool)
    assert np.array_equal(system.contact_count, overlap.sum(axis=1))
    assert overlap.sum() > len(g)  # the packing is dense enough to test something


def test_a_checkpoints_springs_past_each_rows_count_are_zero():
    """The list's buffers past a row's count hold what np.empty gave: the checkpoint's copy
    writes zeros there and keeps every entry within the counts."""
    system = GrainSystem(random_packing(2, 300, np.random.default_rng(3)), params(2),
                         PlaneWalls(), 1e-7, skin=0.2e-3)
    system.prepare()
    system.run(3)
    c = system.contacts
    past = np.arange(c.capacity)[None, :] >= c.counts[:, None]
    assert past.any() and (~past).any()
    c.shear[past] = np.nan  # what a reused buffer may hold
    c.active[past] = 7
    saved = c.arrays(system.grains.pid)
    assert np.all(saved["shear"][past] == 0.0) and np.all(saved["active"][past] == 0)
    assert np.array_equal(saved["shear"][~past], c.shear[~past])
    assert np.array_equal(saved["active"][~past], c.active[~past])


def test_tangential_history_survives_rebuild_and_reorder():
    """Two grains pressed together and sheared: the spring is carried by partner id through
    a rebuild that re-sorts the grains, and dropped when the contact opens."""
    r = 0.5e-3
    # a lone grain listed first but lying highest: sorting by cell moves it to the end
    grains = Grains.spheres([[0, 0, 0.01], [0, 0, 0], [0, 0, 2 * r - 1e-5]], [r, r, r], 2650.0,
                            vel=[[0, 0, 0], [0, 0, 0], [1e-3, 0, 0]])
    grains.pid[:] = [9, 5, 3]
    system = GrainSystem(grains, params(3, friction=10.0), PlaneWalls(), 1e-7, skin=0.1e-3)
    system.prepare()
    system.run(5)
    assert list(system.grains.pid) == [5, 3, 9]
    pid = system.grains.pid
    shear = {a: system.contacts.spring(pid, a, b)[0] for a, b in ((5, 3), (3, 5))}
    assert np.linalg.norm(shear[5]) > 0
    np.testing.assert_array_equal(shear[5], -shear[3])  # one spring, seen from either side
    # reorder by hand to the reverse order and rebuild: the springs must follow the ids
    system.grains.reorder(np.array([2, 1, 0]))
    for name in system._per_grain():
        setattr(system, name, getattr(system, name)[::-1].copy())
    old_partners = system.contacts.partner_pids(system.grains.pid[::-1])
    grid, order, cell_start = system.contacts.sort_order(
        system.grains.pos, system.cutoff, system.domain_lo, system.domain_hi, system.periodic, 3)
    assert list(order) == [1, 2, 0]
    identity_rows = np.array([2, 1, 0])  # row r of old_partners belongs to the grain now at 2-r
    system.grains.reorder(order)
    system.contacts.build(system.grains.pos, system.grains.pid, grid, cell_start, system.cutoff,
                          identity_rows[order], old_partners)
    pid = system.grains.pid
    after = {a: system.contacts.spring(pid, a, b)[0] for a, b in ((5, 3), (3, 5))}
    assert list(system.grains.pid) == [3, 5, 9]
    for pid in (3, 5):
        np.testing.assert_array_equal(after[pid], shear[pid])
    system.forces_current = False
    system.grains.vel[:] = 0.0
    system.grains.vel[0, 2] = 1.0  # pid 3, the upper grain, moves up and pid 5 down: apart
    system.grains.vel[1, 2] = -1.0
    system.run(200)
    c = system.contacts  # entries past a row's count mean nothing (the buffers are reused)
    assert not any(c.active[i, :c.counts[i]].any() for i in range(len(c.counts)))  # dropped


def test_2d_grains_stay_in_the_plane():
    rng = np.random.default_rng(3)
    grains = random_packing(2, 100, rng)
    grains.vel[:] = rng.normal(0, 0.1, (100, 3))
    grains.vel[:, 1] = 0.0
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1))
    system = GrainSystem(grains, params(2, gz=-9.81), walls, 1e-6, skin=0.2e-3)
    system.run(300)
    g = system.grains
    assert not g.pos[:, 1].any() and not g.vel[:, 1].any()
    assert not g.omega[:, 0].any() and not g.omega[:, 2].any()
    assert g.omega[:, 1].any()


def test_momentum_is_conserved_between_free_grains():
    rng = np.random.default_rng(11)
    grains = random_packing(3, 300, rng)
    grains.vel[:] = rng.normal(0, 0.05, (300, 3))
    system = GrainSystem(grains, params(3), PlaneWalls(), 1e-6, skin=0.2e-3)
    p0 = (system.grains.mass[:, None] * system.grains.vel).sum(axis=0)
    system.run(500)
    p1 = (system.grains.mass[:, None] * system.grains.vel).sum(axis=0)
    scale = (system.grains.mass[:, None] * np.abs(system.grains.vel)).sum()
    assert np.abs(p1 - p0).max() < 1e-12 * scale


def test_grain_rests_on_fixed_boundary_spheres_with_its_weight():
    """A grain dropped on a row of fixed spheres (the flume's boundary particles) comes to rest
    in the gap between two of them, each pushing with F = m g / (2 cos(alpha))."""
    r = 0.5e-3
    spacing = 1.5 * r  # boundary spheres of radius r/2 at 1.5 r apart, like SPH walls at dx
    xs = (np.arange(-5, 6)) * spacing
    floor = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    pos = np.vstack([floor, [[0.5 * spacing, 0.0, 3 * r]]])
    radius = np.concatenate([np.full(len(xs), 0.5 * r), [r]])
    kind = np.concatenate([np.ones(len(xs)), [0]])
    grains = Grains.spheres(pos, radius, 2650.0, kind=kind)
    system = GrainSystem(grains, params(2, gz=-9.81), PlaneWalls(), 1e-6, skin=0.2e-3)
    system.run(40000)
    g = system.grains
    free = np.flatnonzero(g.kind == 0)[0]
    assert np.linalg.norm(g.vel[free]) < 1e-4
    assert system.contact_count[free] == 2
    assert g.pos[free, 0] == pytest.approx(0.5 * spacing, abs=1e-7)  # centred in the gap
    # static balance: the two contact forces carry the weight; overlap = F / K^n
    reach = 1.5 * r
    half_gap = 0.5 * spacing
    cos_alpha = math.sqrt(reach**2 - half_gap**2) / reach
    force = g.mass[free] * 9.81 / (2 * cos_alpha)
    height = math.sqrt((reach - force / 1000.0) ** 2 - half_gap**2)
    assert g.pos[free, 2] == pytest.approx(height, rel=1e-4)
    assert not g.vel[g.kind == 1].any() and np.array_equal(g.pos[g.kind == 1], floor)


def test_lifted_gate_holds_grains_then_lets_them_through():
    """A finite wall (a gate over z >= its lower edge) with a prescribed lift: the grain pressed
    against it by a sideways gravity stays until the gate's edge rises above it."""
    from sphdem.motion import LinearLift

    r = 0.5e-3
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1))
    walls.add("gate", (0.01, 0, 0), (-1, 0, 0), lo=(-np.inf, -np.inf, 0.0),
              motion=LinearLift(height=4 * r, duration=0.01, start=0.01))
    grains = Grains.spheres([[0.01 - r, 0, r]], [r], 2650.0)
    system = GrainSystem(grains, params(2, gx=2.0, gz=-9.81), walls, 1e-6, skin=0.2e-3)
    system.run(9000)  # t = 0.009 s: the gate has not moved, the grain leans on it
    assert system.grains.pos[0, 0] < 0.01 - 0.99 * r
    assert abs(system.grains.vel[0, 0]) < 1e-3
    system.run(51000)  # t = 0.06 s: the gate's edge is 2 R above the floor: the grain rolled on
    assert system.walls.point[1, 2] == pytest.approx(4 * r)
    assert system.grains.pos[0, 0] > 0.01 + r


def test_a_limited_wall_has_an_edge():
    """finite_plane_contact: planar where the projection is in the wall's box; at the rim, the
    contact is with the edge (normal from the edge to the centre), so a sphere sliding over a
    corner meets the second wall without a jump in overlap."""
    import numpy as np

    from sphdem.dem.wall_contacts import finite_plane_contact

    point = np.zeros(3)
    normal = np.array([0.0, 0.0, 1.0])
    lo = np.array([0.0, -np.inf, -np.inf])  # a floor over x >= 0 (a tail floor after a pit)
    hi = np.full(3, np.inf)
    r = 1.0
    nx, ny, nz, overlap = finite_plane_contact(0.5, 0.0, 0.9, r, point, normal, lo, hi)
    assert (nx, ny, nz) == (0.0, 0.0, 1.0) and abs(overlap - 0.1) < 1e-15
    # centre beyond the rim, over the pit: the edge at x = 0 pushes along (x, z) / |(x, z)|
    nx, ny, nz, overlap = finite_plane_contact(-0.6, 0.0, 0.0, r, point, normal, lo, hi)
    assert abs(nx + 1.0) < 1e-15 and abs(overlap - 0.4) < 1e-15
    nx, ny, nz, overlap = finite_plane_contact(-0.3, 0.0, 0.4, r, point, normal, lo, hi)
    assert abs(nx + 0.6) < 1e-12 and abs(nz - 0.8) < 1e-12 and abs(overlap - 0.5) < 1e-12
    # entering the wall's box just above the floor: the overlap is continuous across the rim
    left = finite_plane_contact(-1e-9, 0.0, 0.1, r, point, normal, lo, hi)[3]
    right = finite_plane_contact(1e-9, 0.0, 0.1, r, point, normal, lo, hi)[3]
    assert abs(left - right) < 1e-6
    assert finite_plane_contact(-1.5, 0.0, 0.0, r, point, normal, lo, hi)[3] <= 0.0


class _EveryWallPair(GrainSystem):
    """The oracle: every grain visits every wall at every sub-step (a margin wider than the
    box: every pair is a candidate, every grain holds a row of wall springs)."""

    def mark_wall_candidates(self):
        self.wall_contacts.mark(self.grains.pos, self.grains.radius, self.walls, 1.0,
                                self.last_contact_duration)


def test_wall_candidates_give_the_forces_of_every_pair():
    """Grains tumbling in a walled pit with a rim and a gate: visiting only the (grain, wall)
    pairs marked at each list build gives bit for bit the trajectories, springs and contact
    times of visiting every pair at every sub-step, and most pairs are left out."""
    from sphdem.motion import LinearLift

    def run(system_class):
        rng = np.random.default_rng(3)
        r = 0.5e-3
        walls = PlaneWalls()
        walls.add("floor", (0, 0, 0), (0, 0, 1))
        walls.add("x-", (0, 0, 0), (1, 0, 0))
        walls.add("rim", (0.01, 0, 0.004), (0, 0, 1), lo=(0.01, -np.inf, -np.inf))
        walls.add("x+", (0.01, 0, 0), (-1, 0, 0), hi=(np.inf, np.inf, 0.004))
        walls.add("gate", (0.006, 0, 0), (-1, 0, 0), lo=(-np.inf, -np.inf, 0.002),
                  motion=LinearLift(height=4 * r, duration=0.002, start=0.0))
        pos = np.column_stack([rng.uniform(0.001, 0.009, 120), np.zeros(120),
                               rng.uniform(0.001, 0.012, 120)])
        grains = random_packing(2, 120, rng)
        grains = Grains.spheres(pos, grains.radius * 0.8, 2650.0)
        grains.vel[:, 0] = rng.normal(0.0, 0.3, 120)
        grains.vel[:, 2] = rng.normal(0.0, 0.3, 120)
        system = system_class(grains, params(2, gx=3.0, gz=-9.81), walls, 2e-6, skin=0.1e-3)
        system.run(3000)
        return system

    marked, every = run(GrainSystem), run(_EveryWallPair)
    assert marked.contacts.builds > 10  # the candidates were marked again many times
    assert marked.wall_contacts.marked_fraction < 0.5
    assert len(marked.wall_contacts.shear) < len(marked.grains)  # rows only near a wall
    assert every.wall_contacts.marked_fraction == 1.0
    for a, b in ((marked.grains.pos, every.grains.pos), (marked.grains.vel, every.grains.vel),
                 (marked.wall_shear, every.wall_shear),
                 (marked.last_contact_duration, every.last_contact_duration)):
        assert np.array_equal(a, b)
    assert every.last_contact_duration.max() > 0.0  # wall contacts opened and closed


def full_list_oracle(system):
    """Force, torque, energy and contact count of every free grain, summed over the ordered
    pairs (i, j) of a brute-force search, each evaluated from i's side with a fresh spring (the
    full-list form the half list replaced)."""
    from sphdem.dem.contact import contact_torque, rolling_resistance
    from sphdem.dem.drivers import pair_slip_velocity
    g, prm = system.grains, system.params
    n = len(g)
    out = {"force": np.zeros((n, 3)), "torque": np.zeros((n, 3)), "energy": np.zeros(n),
           "contacts": np.zeros(n, dtype=int)}
    fixed = g.kind == 1
    inv = np.where(fixed, 0.0, 1.0 / g.mass)
    period = np.where(system.box > 0, system.box, 1.0)
    for i in np.flatnonzero(~fixed):
        sep = g.pos[i] - g.pos
        sep -= system.box * np.round(sep / period)
        dists = np.linalg.norm(sep, axis=1)
        for j in np.flatnonzero((dists < g.radius[i] + g.radius) & (np.arange(n) != i)):
            dist = float(dists[j])
            reach = g.radius[i] + g.radius[j]
            nx, ny, nz = sep[j] / dist
            rv = pair_slip_velocity(i, j, nx, ny, nz, g.vel, g.omega, g.radius)
            cf = system.contact_law(nx, ny, nz, reach - dist, *rv, 0.0, 0.0, 0.0, system.dt,
                                    1.0 / (inv[i] + inv[j]),
                                    g.radius[i] * g.radius[j] / reach, False, prm)
            fn = cf[6]
            out["force"][i] += cf[:3]
            out["torque"][i] += contact_torque(g.radius[i], nx, ny, nz, cf[0] - fn * nx,
                                               cf[1] - fn * ny, cf[2] - fn * nz)
            out["torque"][i] += rolling_resistance(*(g.omega[i] - g.omega[j]), fn,
                                                   g.radius[i] * g.radius[j] / reach,
                                                   g.inertia[i], system.dt, prm)
            out["energy"][i] += cf[7] if fixed[j] else 0.5 * cf[7]
            out["contacts"][i] += 1
    return out


HERTZ = dict(contact_modulus=5.5e7, contact_shear_modulus=2.1e7, wall_contact_modulus=1.1e8,
             wall_contact_shear_modulus=4.2e7, hertz_damping=0.48)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("extra", [0.5, 1.5])
@pytest.mark.parametrize("law", ["linear", "hertz-mindlin"])
def test_half_list_forces_equal_the_full_pair_sum(dim, extra, law):
    """The half list (each pair once, +F and -F, slabs in two colours around a periodic axis)
    gives every grain the same force, torque, energy and contact count as the sum over all
    ordered pairs. Two lengths of the periodic axis give an even and an odd cell count (the
    odd one joins its last cell to slab 0)."""
    rng = np.random.default_rng(11)
    radius, spread, skin = 0.5e-3, 0.3, 0.2e-3
    cutoff = 2.0 * radius * (1 + spread) + skin  # at most: the list's cells are at least this
    periods = (12 if dim == 2 else 6) + extra
    extent = np.array([periods * cutoff, cutoff * (3 if dim == 3 else 0), cutoff * 4])
    spacing = 2.2 * radius  # the density of random_packing: contacts, but not too many
    n = int(np.prod(extent[extent > 0]) / spacing ** dim)
    pos = rng.uniform(0.0, 1.0, (n, 3)) * extent
    grains = Grains.spheres(pos, radius * rng.uniform(1 - spread, 1 + spread, n), 2650.0)
    grains.vel[:] = rng.normal(0.0, 0.05, grains.vel.shape)
    grains.omega[:] = rng.normal(0.0, 50.0, grains.omega.shape)
    if dim == 2:
        grains.vel[:, 1] = 0.0
        grains.omega[:, [0, 2]] = 0.0
    grains.kind[rng.random(len(grains)) < 0.1] = 1  # some fixed grains
    lo = np.zeros(3)
    hi = np.array([extent[0], 1.0, 1.0])
    from sphdem.dem.contact import CONTACT_LAWS

    extra_params = HERTZ if law == "hertz-mindlin" else {}
    system = GrainSystem(grains, params(dim, rolling_friction=0.05, **extra_params), PlaneWalls(),
                         1e-7, skin=skin, domain_lo=lo, domain_hi=hi,
                         periodic=np.array([True, False, False]), contact_law=CONTACT_LAWS[law])
    system.prepare()
    assert system.contacts.slabs.wrap and system.contacts.slabs.count >= 4
    expected = full_list_oracle(system)
    g = system.grains
    assert expected["contacts"].sum() > len(g)  # dense enough to test something
    np.testing.assert_array_equal(system.contact_count, expected["contacts"])
    scale_f = np.abs(expected["force"]).max()
    scale_t = np.abs(expected["torque"]).max()
    np.testing.assert_allclose(g.force, expected["force"], rtol=0, atol=1e-12 * scale_f)
    np.testing.assert_allclose(g.torque, expected["torque"], rtol=0, atol=1e-12 * scale_t)
    np.testing.assert_allclose(g.elastic_energy, expected["energy"], rtol=1e-12, atol=0)


def test_a_full_list_checkpoint_restarts_with_its_springs():
    """Checkpoints written before the half list hold every pair twice (a row per grain, the
    two springs negatives of each other). Restored, each pair keeps its spring."""
    rng = np.random.default_rng(5)
    grains = random_packing(3, 300, rng)
    grains.vel[:] = rng.normal(0.0, 0.02, grains.vel.shape)
    system = GrainSystem(grains, params(3, friction=10.0), PlaneWalls(), 1e-7, skin=0.2e-3)
    system.run(30)
    arrays = system.state_arrays()
    pid, counts = arrays["pid"], arrays["contact_counts"]
    index = {int(p): i for i, p in enumerate(pid)}
    rows = [[] for _ in pid]
    for i in range(len(pid)):
        for k in range(counts[i]):
            entry = (arrays["contact_partner_pid"][i, k], arrays["contact_shear"][i, k],
                     arrays["contact_active"][i, k])
            rows[i].append(entry)
            j = index[int(entry[0])]
            rows[j].append((pid[i], -entry[1], entry[2]))
    width = max(len(r) for r in rows)
    full = dict(arrays, contact_counts=np.array([len(r) for r in rows], dtype=np.int32),
                contact_partner_pid=np.full((len(pid), width), -1, dtype=np.int64),
                contact_shear=np.zeros((len(pid), width, 3)),
                contact_active=np.zeros((len(pid), width), dtype=np.uint8))
    for i, row in enumerate(rows):
        for k, (partner, spring, active) in enumerate(row):
            full["contact_partner_pid"][i, k] = partner
            full["contact_shear"][i, k] = spring
            full["contact_active"][i, k] = active
    restored = GrainSystem(Grains.from_persistent(full), params(3, friction=10.0), PlaneWalls(),
                           1e-7, skin=0.2e-3)
    restored.restore(full, system.scalars())
    springs = 0
    for i in range(len(pid)):
        for k in range(counts[i]):
            a, b = int(pid[i]), int(arrays["contact_partner_pid"][i, k])
            before, was_active = system.contacts.spring(system.grains.pid, a, b)
            after, is_active = restored.contacts.spring(restored.grains.pid, a, b)
            assert is_active == was_active
            if was_active:  # an inactive entry's spring is never read (and not kept)
                np.testing.assert_array_equal(after, before)
                springs += np.any(before != 0)
    assert springs > 50


def test_a_bed_still_in_the_air_is_not_at_rest():
    """settle() on a grain released 2 mm above the floor with a short grain step (1.5e-7 s,
    that of 0.2 mm sand), given 0.5 ms (the fall takes 20 ms): the grain is falling, so settle
    reports no rest. Checked every 200 steps (30 us, 0.3 mm/s of fall, under the 1 mm/s rest
    speed) it read as at rest at the first check; the first check now comes when a falling
    grain would be at twice the rest speed."""
    from sphdem.dem.packing import settle

    r = 0.1e-3
    walls = PlaneWalls()
    walls.add("floor", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    grains = Grains.spheres([[0.0, 0.0, 2e-3 + r]], [r], 2650.0)
    system = GrainSystem(grains, params(2, gz=-9.81), walls, 1.5e-7, skin=0.1e-3)
    assert not settle(system, rest_speed=1e-3, max_time=5e-4)
    assert system.grains.vel[0, 2] < -2e-3  # still falling


def test_a_held_bed_skips_its_substeps_with_the_same_result():
    """Fixed grains at rest under gravity: run() advances the clock and the sub-step count
    without integrating, and the positions are those of the integrated run (unchanged); one
    free grain makes the system integrate again."""
    pos = [[0.0, 0.0, 0.5e-3], [1.0e-3, 0.0, 0.5e-3], [0.5e-3, 0.0, 1.4e-3]]
    kind = [1, 1, 1]
    grains = Grains.spheres(pos, [0.5e-3] * 3, 2650.0, kind=kind)
    system = GrainSystem(grains, params(2, gz=-9.81), PlaneWalls(), 1e-6, skin=0.2e-3)
    assert system.motionless()
    system.run(10)
    assert system.time == pytest.approx(10e-6) and system.substeps == 10
    assert np.array_equal(system.grains.pos, np.array(pos))
    moving = Grains.spheres(pos, [0.5e-3] * 3, 2650.0, kind=[1, 1, 0])
    falling = GrainSystem(moving, params(2, gz=-9.81), PlaneWalls(), 1e-6, skin=0.2e-3)
    assert not falling.motionless()
    falling.run(10)
    assert falling.grains.vel[2, 2] < 0.0

"""Sleeping grains (dem.sleeping = "at-rest", dem/sleep.py): the loops against brute force, the
wake tests both ways, and runs A/B against the same runs with every grain awake (issue 20, 3)."""
import csv

import numpy as np
import pytest

import sphdem
from sphdem.case.registry import build_grain_scene
from sphdem.dem.contacts import marked_slab_rows
from sphdem.dem.sleep import AtRest, CheckArrays, linear_load_pass, wake_by_neighbours

#: the settled 2D bed of test_dem.py (the same cache key): 0.85 mm sand, 30 mm x 10 mm
BED = ["grains.diameter_spread=0.2", "geometry.bed_length=0.03", "geometry.bed_height=0.01"]
AT_REST = ['dem.sleeping="at-rest"']
#: a shorter rest before sleeping, for the tests of the wake rules (the A/B runs keep 0.02 s)
QUICK_SLEEP = AT_REST + ["dem.sleep_time=0.005"]


def settled_bed(extra=()):
    case = sphdem.load_case("bed", BED + list(extra))
    return case, build_grain_scene(case).system


def until_asleep(case, system):
    """Sub-steps for 2.5 x dem.sleep_time: long enough for a still bed to fall asleep."""
    return int(2.5 * case.dem.sleep_time / system.dt) + 1


def by_id(system, values):
    return values[np.argsort(system.grains.pid)]


def test_loops_match_brute_force():
    """wake_by_neighbours and the load pass against every pair of the bed by brute force."""
    case, system = settled_bed(AT_REST)
    system.run(1)
    g = system.grains
    n = len(g)
    rng = np.random.default_rng(3)
    asleep = (rng.random(n) < 0.6).astype(np.uint8)
    vel = rng.normal(0.0, 2e-3, (n, 3))
    vel[:, 1] = 0.0
    omega = np.zeros((n, 3))
    wake_speed = 2e-3
    rows = system.contacts.rows()
    slabs = marked_slab_rows(system.contacts.slabs, rows.table, rows.counts,
                             (asleep == 0).view(np.uint8))
    woken = np.zeros(n, dtype=np.uint8)
    wake_by_neighbours(slabs.grains, rows, g.arrays()._replace(vel=vel, omega=omega), asleep,
                       wake_speed, woken)
    # brute force: every pair within the list's cutoff (the list holds exactly those)
    d = np.linalg.norm(g.pos[:, None, :] - g.pos[None, :, :], axis=2)
    listed = (d < system.cutoff) & ~np.eye(n, dtype=bool)
    fast_awake = (asleep == 0) & (np.linalg.norm(vel, axis=1) > wake_speed)
    expected = (asleep == 1) & (listed & fast_awake[None, :]).any(axis=1)
    np.testing.assert_array_equal(woken.astype(bool), expected)
    assert expected.sum() > 10 and (~expected & (asleep == 1)).sum() > 10  # both kinds present

    reach = g.radius[:, None] + g.radius[None, :]
    touching = (d < reach) & ~np.eye(n, dtype=bool)
    expected_load = (case.dem.normal_stiffness * np.where(touching, reach - d, 0.0)).sum(axis=1)
    resting = (rng.random(n) < 0.5).astype(np.uint8)
    load = np.zeros(n)
    busy = np.zeros(n, dtype=np.uint8)
    for colour in (0, 1):
        linear_load_pass(colour, system.contacts.slabs.order(), g.arrays(), rows, system.box,
                         system.params,
                         CheckArrays(resting, load, busy))
    np.testing.assert_allclose(load, expected_load, rtol=1e-12, atol=1e-12 * expected_load.max())
    np.testing.assert_array_equal(busy.astype(bool), (touching & (resting == 0)[None, :]).any(axis=1))


@pytest.mark.long  # 65 s (fresh bed cache); the figures are in docs/validation.md
def test_a_still_bed_falls_asleep_where_it_lay():
    """A/B: the settled bed for 2.5 x dem.sleep_time (0.025 s; the default 0.02 s doubles the
    test's time) with every grain awake and with sleeping. The sleeping run puts every grain to sleep and then skips its sub-steps, and ends
    where the awake run does, within 0.1 d50 grain by grain (the issue's bar)."""
    finals = {}
    for label, extra in (("awake", []), ("asleep", AT_REST)):
        case, system = settled_bed(extra + ["dem.sleep_time=0.01"])
        system.run(until_asleep(case, system))
        finals[label] = by_id(system, system.grains.pos.copy())
    assert system.sleep.sleeping == len(system.grains)
    assert system.motionless()
    d50 = case.grains.diameter
    shift = np.linalg.norm(finals["asleep"] - finals["awake"], axis=1).max()
    assert shift < 0.1 * d50
    before = system.time
    system.run(100)  # asleep: only the clock
    assert system.time == pytest.approx(before + 100 * system.dt)
    assert np.array_equal(by_id(system, system.grains.pos), finals["asleep"])


def asleep_bed():
    case, system = settled_bed(QUICK_SLEEP)
    system.run(until_asleep(case, system))
    assert system.sleep.sleeping == len(system.grains)
    return case, system


def top_grain(system):
    g = system.grains
    return int(np.argmax(g.pos[:, 2]))


@pytest.mark.parametrize("fraction,wakes", [(0.05, False), (0.2, True)])
def test_a_fluid_force_change_wakes_a_sleeper_above_its_threshold(fraction, wakes):
    """dem.wake_force_change = 0.1: a steady fluid force of 0.05 m g on the top grain leaves it
    asleep; one of 0.2 m g wakes it at the next check (every grain else stays asleep, so that
    the threshold, not the check, decides)."""
    case, system = asleep_bed()
    g = system.grains
    i = top_grain(system)
    weight = g.mass[i] * 9.81
    force = np.zeros_like(g.external_force)
    force[i, 0] = fraction * weight  # sideways: it also cannot be balanced by the contacts
    system.set_external_force(force)
    system.run(case.dem.sleep_check_every + 1)
    asleep = system.sleep.asleep.astype(bool)
    assert asleep[i] != wakes
    assert asleep.sum() >= len(g) - 1


def test_a_grain_lifted_off_wakes_its_neighbours_and_no_others():
    """The top grain pulled up by 3 m g wakes by its fluid force, lifts off faster than
    dem.wake_speed, and wakes its listed partners at once; the grains farther than four list
    cutoffs stay asleep (seen: 7 woke, the farthest at 2.5 cutoffs). Negative control: with
    dem.wake_speed out of reach (and the load test of the neighbours, 2.5 x their load, too),
    its neighbours sleep on."""
    for wake_speed, change, neighbours_wake in ((2e-3, 0.1, True), (1e3, 2.5, False)):
        case, system = settled_bed(QUICK_SLEEP + [f"dem.wake_speed={wake_speed}",
                                                  f"dem.wake_force_change={change}"])
        system.run(until_asleep(case, system))
        assert system.sleep.sleeping == len(system.grains)
        g = system.grains
        i = top_grain(system)
        pid_i = g.pid[i]
        force = np.zeros_like(g.external_force)
        force[i, 2] = 3.0 * g.mass[i] * 9.81
        system.set_external_force(force)
        system.run(30 * case.dem.sleep_check_every)  # net 2 g up: past 2e-3 m/s in ~90 sub-steps
        g = system.grains  # re-sorts may have moved the grains in memory
        i = int(np.flatnonzero(g.pid == pid_i)[0])
        assert not system.sleep.asleep[i]
        assert g.vel[i, 2] > wake_speed or not neighbours_wake
        d = np.linalg.norm(g.pos - g.pos[i], axis=1)
        near = (d < system.cutoff) & (np.arange(len(g)) != i)
        far = d > 4 * system.cutoff
        assert near.sum() >= 2
        asleep = system.sleep.asleep.astype(bool)
        if neighbours_wake:
            assert not asleep[near].any()
        else:
            assert asleep[near].all()
        awake_d = np.sort(d[~asleep]) / system.cutoff
        # the neighbours, released, may wake theirs: a short cascade, not the bed
        assert asleep[far].all() and (~asleep).sum() <= 12, f"awake at (cutoffs) {awake_d}"


def test_a_sleeper_wakes_when_its_contact_load_changes():
    """Every grain asleep; the grains of the top layer are pressed down by 1 m g each (a
    surcharge): they wake by their fluid force and sink, slower than dem.wake_speed out of
    reach, so that the grains under them wake only by the change of their contact load."""
    case, system = settled_bed(QUICK_SLEEP + ["dem.wake_speed=1e3"])
    system.run(until_asleep(case, system))
    assert system.sleep.sleeping == len(system.grains)
    g = system.grains
    top = g.pos[:, 2] > g.pos[:, 2].max() - g.radius.max()
    under = (~top) & (g.pos[:, 2] > g.pos[:, 2].max() - 3 * g.radius.max())
    pids_under = g.pid[under]
    force = np.zeros_like(g.external_force)
    force[top, 2] = -g.mass[top] * 9.81
    system.set_external_force(force)
    system.run(20 * case.dem.sleep_check_every)
    g = system.grains
    woke_under = ~system.sleep.asleep.astype(bool)[np.isin(g.pid, pids_under)]
    assert woke_under.mean() > 0.5
    assert system.sleep.wakes > top.sum()


COLUMN = ["geometry.column_width=0.024", "geometry.column_height=0.024",
          "geometry.channel_length=0.1", "time.end=0.4", "output.progress=false",
          "output.vtk=false"]


def column_run(tmp_path, label, extra):
    case = sphdem.load_case("column-collapse", COLUMN + extra)
    summary = sphdem.run_case(case, tmp_path / label)
    return case, summary["final"]


@pytest.mark.long  # 72 s (fresh bed cache); the figures are in docs/validation.md
def test_a_column_collapse_ends_as_with_every_grain_awake(tmp_path):
    """A/B: a 24 mm column of 2 mm grains to 0.4 s, awake and with sleeping: the same runout
    within 2% and the same final height within 0.1 d50 (the issue's bars); grains slept."""
    case, awake = column_run(tmp_path, "awake", [])
    _, asleep = column_run(tmp_path, "asleep", AT_REST)
    assert asleep["grain_sleeps"] > 0.5 * asleep["n_grains"]
    assert asleep["runout"] == pytest.approx(awake["runout"], rel=0.02)
    assert abs(asleep["final_height"] - awake["final_height"]) < 0.1 * case.grains.diameter


def test_a_restart_with_sleepers_matches_the_uninterrupted_run(tmp_path):
    """Stopped and restarted while grains sleep (a 12 mm column of 2 mm grains, stopped at
    0.22 s): the sleep state comes back from the checkpoint and the two runs agree bit for bit
    in every gauge."""
    base = ["geometry.column_width=0.012", "geometry.column_height=0.012",
            "geometry.channel_length=0.04", "time.end=1.0", "output.progress=false",
            "output.vtk=false", "dem.dt_factor=0.2"] + QUICK_SLEEP
    n = 12000
    full = sphdem.load_case("column-collapse", base + [f"time.max_steps={2 * n}"])
    sphdem.run_case(full, tmp_path / "full")
    half = sphdem.load_case("column-collapse", base + [f"time.max_steps={n}"])
    first = sphdem.run_case(half, tmp_path / "split")
    assert first["final"]["sleeping_grains"] > 0
    sphdem.run_case(full, tmp_path / "split", restart=True)
    a, b = (last_gauges(tmp_path / label / "series.csv") for label in ("full", "split"))
    assert a == b
    assert int(a["grain_sleeps"]) > int(first["final"]["grain_sleeps"])  # slept on after it


def last_gauges(path):
    """The last row of series.csv, without the wall-clock columns."""
    with open(path) as f:
        row = list(csv.DictReader(f))[-1]
    return {k: v for k, v in row.items() if k not in ("wall_time", "steps_per_second")}

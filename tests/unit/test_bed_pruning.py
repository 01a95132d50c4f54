"""Taking grains out of a settling bed (bed.after_prune): 'carry-state' keeps every other grain's
state and the springs between the grains kept, exactly, against the state before the cut."""
import numpy as np
import pytest

import sphdem
from sphdem.case.grain_builders import kept_with_state, rebuilt_from_positions
from sphdem.case.registry import build_grain_scene

#: a small 2D bed, not cached: test_dem.py's bed test asks that it builds its own
SMALL_BED = ["geometry.bed_length=0.03", "geometry.bed_height=0.01",
             "grains.diameter_spread=0.2", "bed.cache=false"]
#: the sideways gravity [m/s^2] that sets the bed moving
TILT = 2.0


@pytest.fixture(scope="module")
def shaken_bed():
    """A small settled 2D bed, stepped with gravity tilted so that its grains move and its
    springs are loaded."""
    case = sphdem.load_case("bed", SMALL_BED)
    system = build_grain_scene(case).system
    system.params = system.params._replace(gx=TILT)
    system.run(300)
    return case, system


def _springs(system):
    """{(grain id, partner id): tangential spring} of the active pair contacts."""
    arrays = system.contacts.arrays(system.grains.pid)
    out = {}
    for row, pid in enumerate(system.grains.pid):
        for k in range(arrays["counts"][row]):
            if arrays["active"][row, k]:
                out[(int(pid), int(arrays["partner_pid"][row, k]))] = arrays["shear"][row, k]
    return out


def _by_pid(system, name):
    g = system.grains
    return getattr(g, name)[np.argsort(g.pid)]


def _cut(case, system, rebuild):
    # take out the grain with the most contacts, so that many springs lose a partner
    keep = np.ones(len(system.grains), bool)
    gone = int(np.argmax(system.contact_count))
    keep[gone] = False
    after = rebuild(case, system, keep, system.walls, system.domain_lo, system.domain_hi,
                    system.periodic)
    return keep, int(system.grains.pid[gone]), after


def test_carry_state_keeps_the_kept_grains_and_their_springs(shaken_bed):
    case, system = shaken_bed
    springs = _springs(system)
    keep, gone, after = _cut(case, system, kept_with_state)
    assert len(after.grains) == keep.sum()
    order = np.argsort(system.grains.pid[keep])
    for name in ("pos", "vel", "omega", "radius"):
        np.testing.assert_array_equal(_by_pid(after, name),
                                      getattr(system.grains, name)[keep][order])
    kept = {pair: shear for pair, shear in springs.items() if gone not in pair}
    assert len(kept) < len(springs) and any(np.any(s != 0) for s in kept.values())
    carried = _springs(after)
    assert set(carried) == set(kept)
    for pair, shear in kept.items():
        np.testing.assert_array_equal(carried[pair], shear)


def test_resettle_starts_the_kept_grains_from_rest_without_springs(shaken_bed):
    case, system = shaken_bed
    _, _, after = _cut(case, system, rebuilt_from_positions)
    assert np.all(after.grains.vel == 0.0)
    after.prepare()  # its contact list, found from the positions
    springs = _springs(after)
    assert springs and all(np.all(s == 0.0) for s in springs.values())


def test_a_grain_state_out_of_step_with_its_grains_is_refused():
    """dem/system.check_rows_per_grain, which kept_with_state and merge_states call: an array
    with another row count than the grains' is named; a whole state passes."""
    from sphdem.case.flume_builders import merge_states
    from sphdem.dem.system import check_rows_per_grain

    state = {"pos": np.zeros((4, 3)), "vel": np.zeros((4, 3)), "pid": np.arange(4)}
    check_rows_per_grain(state, 4)
    short = dict(state, vel=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="'vel' holds 3 rows for 4 grains"):
        check_rows_per_grain(short, 4)
    with pytest.raises(ValueError, match="'vel'"):
        merge_states(state, short)
    joined = merge_states(state, state)
    assert len(joined["pos"]) == 8 and list(joined["pid"]) == list(range(8))

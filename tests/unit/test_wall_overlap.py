"""Issue 7: a grain bed that overlaps the walls is refused before the run starts."""
from types import SimpleNamespace

import numpy as np
import pytest

from sphdem.case.grain_builders import check_wall_overlaps
from sphdem.case.schema_base import CaseError
from sphdem.dem.walls import PlaneWalls
from sphdem.state import Grains


def _system(wall_x, lo=None, hi=None, floor_z=0.0, floor_ages=None):
    grains = Grains.spheres([[0.001, 0, 0.0005], [0.002, 0, 0.0005]], [0.0005, 0.0005], 2650.0)
    walls = PlaneWalls()
    walls.add("floor", (0, 0, floor_z), (0, 0, 1))
    walls.add("gate", (wall_x, 0, 0), (-1, 0, 0), lo=lo, hi=hi)
    if floor_ages is None:
        return SimpleNamespace(grains=grains, walls=walls)
    # a restored state's wall contacts: (shear, age) per grain and wall
    age = np.zeros((2, 2))
    age[:, 0] = floor_ages
    held = SimpleNamespace(dense=lambda: (np.zeros((2, 2, 3)), age))
    return SimpleNamespace(grains=grains, walls=walls, wall_contacts=held)


def test_grains_resting_on_walls_pass():
    check_wall_overlaps(_system(0.0025))  # the second grain touches the gate


def test_a_wall_through_the_bed_is_refused_with_its_name():
    with pytest.raises(CaseError, match="overlap the wall 'gate'"):
        check_wall_overlaps(_system(0.0022))  # cuts 0.3 radius into the second grain


def test_a_finite_wall_elsewhere_is_not_an_overlap():
    check_wall_overlaps(_system(0.0022, lo=(-np.inf, -np.inf, 0.01)))  # the gate is lifted


def test_a_grain_resting_pressed_into_the_floor_passes_and_one_without_the_contact_does_not():
    # the floor 10% of a radius above the grains' bottoms: both cut into it by 0.05 mm
    pressed = 0.1 * 0.0005
    check_wall_overlaps(_system(0.0025, floor_z=pressed, floor_ages=[1e-3, 2e-3]))
    with pytest.raises(CaseError, match="1 grain\\(s\\) overlap the wall 'floor'"):
        check_wall_overlaps(_system(0.0025, floor_z=pressed, floor_ages=[1e-3, 0.0]))
    with pytest.raises(CaseError, match="2 grain\\(s\\) overlap the wall 'floor'"):
        check_wall_overlaps(_system(0.0025, floor_z=pressed))

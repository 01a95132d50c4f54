"""The water's wall guard (sph/wall_guard.py) against its definition, particle by particle."""
import numpy as np

from sphdem.dem.walls import PlaneWalls
from sphdem.sph.wall_guard import keep_fluid_out_of_walls
from sphdem.state import FLUID, FluidArrays

DEPTH = 0.015
ALLOWANCE = 0.001


def guard(pos, vel, kind, walls, allowance=ALLOWANCE):
    pos, vel = np.array(pos, float), np.array(vel, float)
    flags = np.zeros(len(pos), dtype=np.uint8)
    # the library's bundle (a type defined in a test would enter the loop's disk cache, which
    # a run outside the tests then cannot read); the guard reads pos, vel and kind only
    unread = np.zeros(0)
    fluid = FluidArrays(*[unread] * len(FluidArrays._fields))._replace(
        pos=pos, vel=vel, kind=np.array(kind, dtype=np.int8))
    count = keep_fluid_out_of_walls(fluid, walls.arrays(), walls.solid, allowance, DEPTH,
                                    flags)
    return pos, vel, flags, count


def flume_walls():
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1), hi=(1.0, np.inf, np.inf), solid=True)
    walls.add("gate", (0.5, 0, 0), (-1, 0, 0))  # not solid: water on both sides
    return walls


def test_water_behind_a_floor_is_put_back_and_stops_moving_into_it():
    pos, vel, flags, count = guard([[0.2, 0, -0.004]], [[0.3, 0, -0.13]], [FLUID], flume_walls())
    assert count == 1 and flags[0] == 1
    np.testing.assert_allclose(pos[0], [0.2, 0, 0.0], atol=1e-15)
    np.testing.assert_allclose(vel[0], [0.3, 0, 0.0])  # the tangential motion is kept


def test_water_leaving_the_floor_keeps_its_velocity():
    _, vel, _, count = guard([[0.2, 0, -0.004]], [[0.0, 0, 0.05]], [FLUID], flume_walls())
    assert count == 1
    np.testing.assert_allclose(vel[0], [0.0, 0, 0.05])


def test_what_the_guard_leaves_alone():
    boundary_kind = 1
    pos_in = [[0.2, 0, 0.003],      # in front of the floor
              [0.2, 0, -0.02],      # deeper than the guard's depth: escaped, left to the check
              [0.3, 0, -0.0009],    # behind the face by less than the allowance
              [1.2, 0, -0.004],     # behind the floor's plane but beyond its box
              [0.2, 0, -0.004],     # a boundary particle
              [0.52, 0, 0.05]]      # behind the gate, which is not solid
    kinds = [FLUID, FLUID, FLUID, FLUID, boundary_kind, FLUID]
    vel_in = np.full((6, 3), -0.1)
    pos, vel, flags, count = guard(pos_in, vel_in, kinds, flume_walls())
    assert count == 0 and not flags.any()
    np.testing.assert_array_equal(pos, pos_in)
    np.testing.assert_array_equal(vel, vel_in)


def test_the_allowance_is_where_the_guard_starts():
    """Water behind the face by more than the allowance is put back on the face; by less, it
    is left to the wall's boundary particles; with no allowance the guard acts at the face."""
    behind = [[0.2, 0, -0.0011]], [[0.3, 0, -0.1]], [FLUID]
    pos, _, _, count = guard(*behind, flume_walls())
    assert count == 1
    np.testing.assert_allclose(pos[0], [0.2, 0, 0.0], atol=1e-15)
    within = [[0.2, 0, -0.0009]], [[0.3, 0, -0.1]], [FLUID]
    assert guard(*within, flume_walls())[3] == 0
    assert guard(*within, flume_walls(), allowance=0.0)[3] == 1


def pit_walls():
    """A pit of floor z = -0.08 between an apron (x < 0.7, top z = 0) and its upstream wall
    x = 0.7 (down to the pit floor), as the wall jet's walls are."""
    walls = PlaneWalls()
    walls.add("pit floor", (0, 0, -0.08), (0, 0, 1), solid=True)
    walls.add("pit wall", (0.7, 0, 0), (1, 0, 0), hi=(np.inf, np.inf, 0.0), solid=True)
    walls.add("apron", (0, 0, 0), (0, 0, 1), hi=(0.7, np.inf, np.inf), solid=True)
    return walls


def test_water_at_a_convex_edge_leaves_through_the_nearest_face():
    """Just under the apron's top at the pit's edge, within the allowance of the top, the water
    is left alone (it is not 9 mm inside the pit wall); deeper, it goes up through the top,
    the nearest face, and not sideways through the pit wall."""
    skimming = [[0.691, 0, -0.0005]], [[0.5, 0, -0.1]], [FLUID]
    assert guard(*skimming, pit_walls())[3] == 0
    pos, vel, _, count = guard([[0.691, 0, -0.002]], [[0.5, 0, -0.1]], [FLUID], pit_walls())
    assert count == 1
    np.testing.assert_allclose(pos[0], [0.691, 0, 0.0], atol=1e-15)
    np.testing.assert_allclose(vel[0], [0.5, 0, 0.0])


def test_water_in_a_concave_corner_is_put_out_through_both_faces():
    """Behind the pit floor and the pit wall at once (the corner of the solid): out through the
    nearer face, then the other."""
    pos, vel, _, count = guard([[0.697, 0, -0.082]], [[-0.1, 0, -0.1]], [FLUID], pit_walls())
    assert count == 1
    np.testing.assert_allclose(pos[0], [0.7, 0, -0.08], atol=1e-15)
    np.testing.assert_allclose(vel[0], [0.0, 0, 0.0])


def test_a_moving_wall_stops_the_motion_relative_to_it():
    walls = PlaneWalls()
    walls.add("piston", (0, 0, 0), (1, 0, 0), solid=True)
    walls.velocity[0] = [0.2, 0, 0]
    pos, vel, _, count = guard([[-0.002, 0, 0.1]], [[0.05, 0, 0.0]], [FLUID], walls)
    assert count == 1
    np.testing.assert_allclose(pos[0], [0.0, 0, 0.1], atol=1e-15)
    np.testing.assert_allclose(vel[0], [0.2, 0, 0.0])  # moves with the piston


def test_a_run_leaning_on_the_wall_guard_ends_with_a_warning(capsys):
    """More than WALL_GUARD_WARNING_COUNT corrections: status 'warning', the count in the
    message and on stderr; at the count itself the run stays 'completed'."""
    from types import SimpleNamespace

    from sphdem.runner import WALL_GUARD_WARNING_COUNT, Runner

    for count, status in ((WALL_GUARD_WARNING_COUNT, "completed"),
                          (WALL_GUARD_WARNING_COUNT + 1, "warning")):
        run = SimpleNamespace(sim=SimpleNamespace(fluid_wall_corrections=count),
                              status="completed", message="")
        Runner._flag_wall_guard(run)
        assert run.status == status
        err = capsys.readouterr().err
        if status == "warning":
            assert str(count) in run.message and str(count) in err
        else:
            assert run.message == "" and err == ""


def test_the_cuda_kernel_moves_what_the_cpu_loop_moves():
    """The CUDA backend's guard (one thread per particle over guarded_particle, on Numba's CUDA
    simulator here) against the CPU loop: 400 particles scattered about a floor and an end wall
    that meet in a concave corner, with velocities into and out of them; the same moves, the
    same flags and count."""
    import pytest
    pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")
    from sphdem.backends import cuda as gpu

    walls = flume_walls()
    walls.add("end", (1.0, 0, 0), (-1, 0, 0), solid=True)
    rng = np.random.default_rng(7)
    pos = np.column_stack([rng.uniform(0.95, 1.01, 400), np.zeros(400),
                           rng.uniform(-0.008, 0.01, 400)])
    vel = rng.normal(0.0, 0.1, (400, 3))
    kind = np.where(rng.uniform(size=400) < 0.9, FLUID, 1)
    results = []
    for loop in (keep_fluid_out_of_walls, gpu.keep_fluid_out_of_walls):
        p, v = pos.copy(), vel.copy()
        flags = np.zeros(400, dtype=np.uint8)
        unread = np.zeros(0)
        fluid = FluidArrays(*[unread] * len(FluidArrays._fields))._replace(
            pos=p, vel=v, kind=kind.astype(np.int8))
        count = loop(fluid, walls.arrays(), walls.solid, ALLOWANCE, DEPTH, flags)
        gpu.to_host()
        results.append((p, v, flags, count))
    (p_cpu, v_cpu, f_cpu, n_cpu), (p_gpu, v_gpu, f_gpu, n_gpu) = results
    assert n_cpu == n_gpu == int(f_cpu.sum()) > 20
    assert (f_cpu[:, None] * np.abs(p_cpu - pos)).max() > 0.0  # they moved
    np.testing.assert_array_equal(f_gpu, f_cpu)
    np.testing.assert_allclose(p_gpu, p_cpu, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(v_gpu, v_cpu, rtol=1e-12, atol=1e-15)

"""A guard that keeps water out of the solid behind the flume's walls.

sphdem's walls hold the water back with boundary particles whose pressure is extrapolated from
the water (Adami et al. 2012). That force only grows with the water's density next to the wall;
water pressed onto a floor by something other than its own pressure (the reaction of grains
that rest on it, in the reservoir flushing at the paper preset) can slip through the boundary
layers, and a run then stops with a particle escaped. The guard is the kinematic condition of
an impermeable wall, applied after each fluid step: a water particle found behind the face of a
solid wall by more than an allowance (and less than `depth`, where the solid is) is put back on
the face, and its velocity relative to the wall loses the part that points into the wall. The
allowance (simulation.GUARD_ALLOWANCE, half a particle spacing) leaves the water between the
face and the first boundary layer to the boundary particles, whose repulsion grows as the water
comes at them: a guard acting at the face itself held water on the face with its normal velocity
zeroed, so that it never compressed against the wall and was moved again at every step (the 3D
wall jet's side walls, docs/model.md). The allowance also narrows each face's extent at its
finite edges, which in the flumes are the convex edges of a solid block (the pit's top edges):
water skimming the apron's top at the pit's edge is within the allowance of the top face, not
a pit-wall's depth inside the block. Water behind several faces leaves through the nearest
first. A valid run never triggers it:
each correction is counted (`fluid_wall_corrections` in series.csv), so that a run that needs
it says so. docs/model.md, "Walls of the water".
"""
from numba import njit, prange

from ..geometry import inside_box, plane_projection
from ..state import FLUID


@njit(cache=True, inline="always")
def behind_solid_face(px, py, pz, point, normal, lo, hi, allowance, depth):
    """The signed distance of a point in front of a wall face (< 0 behind it), and whether
    the point lies in the solid past the allowance: behind the face by more than `allowance`
    and less than `depth`, within the face's box narrowed by `allowance`."""
    gap, cx, cy, cz = plane_projection(px, py, pz, point, normal)
    return gap, -depth < gap < -allowance and inside_box(cx, cy, cz, lo, hi, allowance)


@njit(cache=True, inline="always")
def nearest_face_behind(px, py, pz, walls, solid, allowance, depth):
    """(w, gap) of the solid face that the point is behind by the least, among those it is
    behind past the allowance (behind_solid_face); (-1, 0) where there is none."""
    nearest = -1
    nearest_gap = 0.0
    for w in range(walls.point.shape[0]):
        if not solid[w]:
            continue
        gap, inside = behind_solid_face(px, py, pz, walls.point[w], walls.normal[w], walls.lo[w],
                                        walls.hi[w], allowance, depth)
        if inside and (nearest < 0 or gap > nearest_gap):
            nearest = w
            nearest_gap = gap
    return nearest, nearest_gap


@njit(cache=True, inline="always")
def guarded_particle(i, fluid, walls, solid, allowance, depth):
    """Fluid particle i after the guard: (moved, x, y, z, v x, y, z). While it is behind a solid
    face (solid[w]) past the allowance (nearest_face_behind), it moves onto the nearest such
    face, and its normal velocity relative to that wall, if it points into the wall, is set to
    zero; at most as many moves as there are walls (a concave corner takes two). The particle
    body of keep_fluid_out_of_walls."""
    x, y, z = fluid.pos[i, 0], fluid.pos[i, 1], fluid.pos[i, 2]
    vx, vy, vz = fluid.vel[i, 0], fluid.vel[i, 1], fluid.vel[i, 2]
    normal, velocity = walls.normal, walls.velocity
    moved = False
    for _ in range(normal.shape[0]):
        w, gap = nearest_face_behind(x, y, z, walls, solid, allowance, depth)
        if w < 0:
            break
        moved = True
        x -= gap * normal[w, 0]
        y -= gap * normal[w, 1]
        z -= gap * normal[w, 2]
        approach = ((vx - velocity[w, 0]) * normal[w, 0] + (vy - velocity[w, 1]) * normal[w, 1]
                    + (vz - velocity[w, 2]) * normal[w, 2])
        if approach < 0.0:
            vx -= approach * normal[w, 0]
            vy -= approach * normal[w, 1]
            vz -= approach * normal[w, 2]
    return moved, x, y, z, vx, vy, vz


@njit(cache=True, parallel=True)
def keep_fluid_out_of_walls(fluid, walls, solid, allowance, depth, corrected):
    """The guard (guarded_particle) on every fluid particle. corrected[i] = 1 where particle i
    was moved; returns their count. fluid: state.FluidArrays; walls: dem/params.WallArrays (the
    same plane walls)."""
    pos = fluid.pos  # stored into: one name per line (docs/architecture.md)
    vel = fluid.vel
    kind = fluid.kind
    for i in prange(pos.shape[0]):
        corrected[i] = 0
        if kind[i] != FLUID:
            continue
        moved, x, y, z, vx, vy, vz = guarded_particle(i, fluid, walls, solid, allowance, depth)
        if moved:
            corrected[i] = 1
            pos[i, 0] = x
            pos[i, 1] = y
            pos[i, 2] = z
            vel[i, 0] = vx
            vel[i, 1] = vy
            vel[i, 2] = vz
    count = 0
    for i in range(pos.shape[0]):
        count += corrected[i]
    return count

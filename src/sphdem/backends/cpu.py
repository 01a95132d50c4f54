"""The CPU backend: Numba `prange` loops on the machine's threads, with their thread scratch,
their chunked or serial scatters and the grains' two-colour half list.

The interface (a second backend implements the same names with the same arguments). Bundles:
`fluid` = state.FluidArrays, `grains` = state.GrainArrays, `pairs` = neighbors.Pairs; records:
`prm` = sph/params.SphParams, `rheology` = sph/params.RheologyParams, `cprm` =
coupling/params.CouplingParams, `dem` = dem/params.DemParams; `fields` =
coupling/params.GrainFluidFields, `out` = coupling/params.GrainFluidForces.

Neighbours (simulation.py, coupling/coupler.py, dem/contacts.ContactList):
- cell_sort(pos, cell_size, domain_lo, domain_hi, periodic, dim) -> (grid, order, cell_start);
- take_rows(record, index): every array of the dataclass `record` (state.SphParticles) replaced
  by its rows `index` (the re-sort of a rebuild: simulation.py); take(array, index) -> its rows
  `index`, a new array; nonzero_rows(flags) -> the indices of the nonzero entries;
  mark_rows(flags, index): flags[index] = True (the coupling's rows: coupling/coupler.py);
  number_rows(out, index): out[index[r]] = r, -1 elsewhere (the wall rows:
  dem/wall_contacts.py);
- fill_neighbor_table(query_pos, target_pos, cells, cutoff, exclude_self, pairs): the rows of
  a neighbour table (`cells` = neighbors.SortedCells); returns the largest count.

Fluid (step.py, simulation.py):
- fluid_pressure(fluid, prm): P from the Tait law;
- wall_state(fluid, pairs, box, wall_acc, prm): the boundary particles' pressure, density and
  ghost velocity;
- strain_rate_and_viscosity(fluid, pairs, box, prm, rheology): shear rate, viscosity, stress;
- fluid_rates(fluid, pairs, box, prm): d rho/dt and dv/dt;
- viscous_parts(fluid, pairs, box, prm, rows, artificial, laminar): a gauge, |dv/dt| of the
  artificial and of the laminar viscosity apart, at the particles `rows`;
- integrate_fluid(fluid, previous, dt, euler, lo, box): the Verlet update (`previous` =
  state.LevelArrays, level n - 1); symplectic_predict(fluid, start, dt, lo, box) and
  symplectic_correct(fluid, start, dt, lo, box) (`start`: level n);
- keep_fluid_out_of_walls(fluid, walls, solid, allowance, depth, corrected): the wall guard
  (water past `allowance` behind a solid face); returns the count of corrections;
- move_body(pos, vel, pos_ref, body, which, offset, velocity): the boundary particles of moving
  body `which` at x_ref + offset with velocity v (a gate's prescribed motion);
- add_acceleration(acc, extra): acc += extra (the coupling's reaction onto the fluid's rates);
- fluid_bounds(pos, kind, lo, hi): the fluid's bounding box into lo and hi (the outflow check's
  shortcut where no drain is); mark_leaving(pos, kind, check, codes) -> the counts (stays,
  drained, outflow, escaped) with each particle's code (`check` = sph/checks.OutflowCheck), and
  leaving_mass(codes, mass, code) -> the mass of one code's particles;
- fluid_extrema(acc, vel, viscosity, rho, kind) -> (max |a|, max |v|, max nu) for the step's
  limits; first_non_finite(pos, vel) and first_outside(pos, lo, hi) -> the first particle or
  grain that fails the run's checks (-1: none); first_moving(vel, omega) -> the first grain
  that moves or spins (-1: none; a held or sleeping bed idles, dem/system.motionless).

Where the state lives (simulation.py, runner.py):
- to_host(): the host's arrays hold the state on return, and host code may change them; a GPU
  backend copies back what its kernels wrote and copies anew at the next kernel (here: nothing
  to do, the loops work on the host's arrays); host_values(array) -> the array, its values
  current on the host (a GPU backend copies back that one array where a kernel wrote it, and
  keeps its copy: the grains' re-sort reads its permutation so, dem/system.py); empty(shape,
  dtype) -> a new array for loops to fill (a GPU backend makes it in device memory: the list
  builds' buffers, dem/contacts.py).

Coupling (coupling/coupler.py; `active` the grains with fluid in reach, `pairs` their rows of
the grain->fluid table):
- fluid_velocity_laplacian(fluid, pairs, box, prm, laplacian);
- grain_fluid_fields(active, grain_pos, fluid, laplacian, pairs, box, prm, cprm, fields,
  scratch): u_bar, rho_bar, mu_bar, grad P and the rest at the grains;
- grain_fluid_forces(active, grains, volume, fields, grain_sum, cprm, out): drag (cprm.drag),
  buoyancy and the viscous term; returns the shortest drag relaxation time;
- spread_reaction(active, force, volume, returns, fluid, pairs, fields, prm, cprm, fluid_acc):
  Newton's third law onto the fluid (fields: grain_fluid_fields' sums W V and pair weights W);
- fluid_porosity(active, grain_pos, fluid_side_volume, fluid, grain_pairs, fluid_pairs, box,
  prm, cprm): eps at every SPH particle (the averaged model);
- grain_volume_near_fluid(active, fluid_side_volume, mobilised, pairs, fields, all_volume,
  mobilised_volume) and suspended_fraction_field(fluid, pairs, box, prm,
  grain_volume, mobilised_volume, alpha): alpha_s of Eq. 17;
- grains_near_fluid(table, counts, fluid_kind) -> the rows with a fluid particle;
- exposed_grains(active, fluid_neighbours, exposed): the grains with a fluid particle within
  2h (fields.fluid_neighbours > 0), every other grain False;
- returning_grains(active, exposed, kind, grain_pos, surface, returns): the grains that hand
  their fluid force back to the water (exposed, free, above the bed surface `surface` =
  coupling/bed.SurfaceGrid);
- grain_solid_sums(grain_pos, fluid_side_volume, needed, cells, prm, grain_sum) and
  lattice_grain_sums(grain_pos, fluid_side_volume, needed, spacing, prm, domain, grain_sum):
  the grain sums of Eq. 30's porosity (`domain` = geometry.Domain);
- grains_at_rest(kind, contacts, sliding, out), slow_grains(kind, contacts, vel, rest_speed,
  out) and mobilised_grains(exposed, kind, contacts, sliding, vel, rule, speed, out): the
  bed's two rules and alpha_s's (coupling/laws.py);
- the paper model's bed boundary (coupling/bed.py; `surface` = bed.SurfaceGrid, `layout` =
  bed.BedLevels): column_tops(pos, radius, in_bed, x_range, surface, tops),
  hold_columns(resting_tops, seen_tops, lower_since, time, hold_time), highest_top(tops) ->
  the highest, mark_fluid_cells(pos, kind, surface, layout, occupied), bed_node_flags(surface,
  layout, occupied, kept), bed_nodes(nodes, surface, layout, pid_start, pos, pid); the
  particles' rebuild: flag_values(values, which, equal, flags) ((values == which) == equal),
  stack_rows(first, second) -> first's rows then second's, full(shape, value, dtype) -> a new
  array of `value` (a GPU backend makes it in device memory).

Grains (dem/system.py):
- grain_body_forces(grains, dem, tallies) (overwrites force, torque, energy and tallies),
  grain_clear_forces(grains, tallies) (zeroes them) and add_grain_contacts(grains, slabs, rows,
  box, dt, dem, contact_law, tallies, selection) (adds the grain-grain contacts of
  `selection` = dem/params.PairSelection; drivers.EVERY_PAIR: all), which the steppers of
  dem/substeps.py compose, and add_force_parts(slow, fast, total) (total = slow + fast, each a
  dem/params.ForceSums: the two parts of the step by size class);
- bond_forces(grains, bonds, index_of_pid, box, dt, dem, broken_tension);
- shift_external_force(force, old_external, new_external): force += new - old, and
  set_rows(target, source): target[:] = source (a new fluid force swapped into the grains'
  forces: dem/system.set_external_force);
- wall_contact_forces(grains, walls, wall_rows, last_contact_duration, dt, dem, contact_law,
  tallies, selection);
- grain_first_half(grains, kick_dt, dt, dem, domain_lo, box): kick and drift, returns the
  largest speed; grain_second_half(grains, dt, dem): the closing half-kick;
- the contact list (dem/contacts.ContactList): slab_layout(pos, grid, cell_order),
  keep_half(full_table, full_counts, slab_of, n_slabs, wrap, table, counts),
  transfer_history(order, new_pid, old_rows, new_rows), partner_ids(table, counts, pid, out),
  slab_rows(slabs, table, counts, marked) (the rows a pass visits);
- the wall springs (dem/wall_contacts.WallContacts): count_near_walls(pos, radius, walls,
  margin, near_count), carry_wall_springs(pos, radius, walls, margin, old_rows, new_rows,
  last_contact_duration);
- sleeping grains (dem/sleep.AtRest; `sleep` = SleepArrays, `check` = CheckArrays):
  wake_by_neighbours(slab_grains, rows, grains, asleep, wake_speed, woken) (marks the
  sleepers to wake, returns whether any) and wake_marked(woken, sleep) (wakes them, clears
  the marks, returns how many); a check: mark_resting(grains, sleep, elapsed, sp, check)
  (check.resting; zeroes check.load and check.busy), add_contact_loads(slabs, grains, rows,
  box, dem, contact_law, check), sleep_decide(grains, tallies, wall_row, walls_move, sleep,
  check, sp) -> (fallen asleep, woken); freeze_tallies(sleep, tallies, energy).
"""
import numpy as np

from ..coupling.bed import (bed_node_flags, bed_nodes, column_tops, highest_top, hold_columns,
                           mark_fluid_cells)
from ..coupling.drivers import (exposed_grains, fluid_porosity, fluid_velocity_laplacian,
                                grain_fluid_fields, returning_grains,
                                grain_fluid_forces, grain_solid_sums, grain_volume_near_fluid,
                                grains_at_rest, grains_near_fluid, mobilised_grains,
                                slow_grains, spread_reaction, suspended_fraction_field)
from ..coupling.porosity_lattice import lattice_grain_sums
from ..dem.checks import first_moving, first_non_finite, first_outside
from ..dem.contacts import marked_slab_rows as slab_rows
from ..dem.contacts import keep_half, partner_ids, slab_layout, transfer_history
from ..dem.drivers import (add_force_parts, add_grain_contacts, bond_forces, set_rows,
                           shift_external_force)
from ..dem.drivers import body_forces as grain_body_forces
from ..dem.drivers import clear_forces as grain_clear_forces
from ..dem.integrator import first_half as grain_first_half
from ..dem.integrator import second_half as grain_second_half
from ..dem.sleep import (add_contact_loads, freeze_tallies, mark_resting, wake_by_neighbours,
                         wake_marked)
from ..dem.sleep import decide as sleep_decide
from ..dem.wall_contacts import carry_wall_springs, count_near_walls, wall_contact_forces
from ..neighbors import cell_sort, fill_neighbor_table
from ..sph.drivers import (fluid_pressure, fluid_rates, strain_rate_and_viscosity, viscous_parts,
                           wall_state)
from ..sph.checks import fluid_bounds, leaving_mass, mark_leaving
from ..sph.integrators import (add_acceleration, integrate_fluid, move_body, symplectic_correct,
                               symplectic_predict)
from ..sph.wall_guard import keep_fluid_out_of_walls
from ..state import (flag_values, full, mark_rows, nonzero_rows, number_rows, stack_rows,
                     take, take_rows)
from ..timestep import fluid_extrema

#: the phases of a step this backend runs: all of them (a backend that runs fewer says so, and
#: a case that needs the others is refused: simulation.py)
PHASES = frozenset({"fluid", "grains", "coupling"})

__all__ = ["fluid_pressure", "fluid_rates", "strain_rate_and_viscosity", "wall_state",
           "viscous_parts",
           "fluid_porosity", "fluid_velocity_laplacian", "grain_fluid_fields", "grain_fluid_forces",
           "spread_reaction", "grain_volume_near_fluid", "suspended_fraction_field",
           "grain_body_forces", "grain_clear_forces",
           "add_grain_contacts", "add_force_parts", "bond_forces", "wall_contact_forces",
           "integrate_fluid",
           "symplectic_predict", "symplectic_correct", "grain_first_half", "grain_second_half",
           "cell_sort", "take_rows", "take", "nonzero_rows", "mark_rows", "number_rows",
           "fill_neighbor_table", "keep_fluid_out_of_walls", "fluid_extrema",
           "first_non_finite", "first_outside", "first_moving",
           "grains_near_fluid", "grain_solid_sums", "lattice_grain_sums", "grains_at_rest",
           "mobilised_grains", "exposed_grains", "returning_grains", "shift_external_force",
           "set_rows",
           "slab_layout", "keep_half", "transfer_history", "partner_ids", "slab_rows",
           "count_near_walls", "carry_wall_springs",
           "wake_by_neighbours", "wake_marked", "mark_resting", "add_contact_loads",
           "sleep_decide", "freeze_tallies", "move_body", "fluid_bounds", "add_acceleration",
           "to_host", "host_values", "empty",
           "slow_grains", "column_tops", "hold_columns", "highest_top", "mark_fluid_cells",
           "bed_node_flags", "bed_nodes", "flag_values", "stack_rows", "full", "mark_leaving",
           "leaving_mass"]


def to_host() -> None:
    """The state is always on the host here: nothing to copy."""


def host_values(array):
    """The array itself: its values are always the host's here."""
    return array


def empty(shape, dtype):
    """np.empty(shape, dtype)."""
    return np.empty(shape, dtype=dtype)

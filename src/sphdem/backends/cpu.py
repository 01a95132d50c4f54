"""The CPU backend: Numba `prange` loops on the machine's threads, with their thread scratch,
their chunked or serial scatters and the grains' two-colour half list.

The interface (a second backend implements the same names with the same arguments). Bundles:
`fluid` = state.FluidArrays, `grains` = state.GrainArrays, `pairs` = neighbors.Pairs; records:
`prm` = sph/params.SphParams, `rheology` = sph/params.RheologyParams, `cprm` =
coupling/params.CouplingParams, `dem` = dem/params.DemParams; `fields` =
coupling/params.GrainFluidFields, `out` = coupling/params.GrainFluidForces.

Fluid (step.py):
- fluid_pressure(fluid, prm): P from the Tait law;
- wall_state(fluid, pairs, box, wall_acc, prm): the boundary particles' pressure, density and
  ghost velocity;
- strain_rate_and_viscosity(fluid, pairs, box, prm, rheology): shear rate, viscosity, stress;
- fluid_rates(fluid, pairs, box, prm): d rho/dt and dv/dt;
- viscous_parts(fluid, pairs, box, prm, rows, artificial, laminar): a gauge, |dv/dt| of the
  artificial and of the laminar viscosity apart, at the particles `rows`;
- integrate_fluid(fluid, previous, dt, euler, lo, box): the Verlet update (`previous` =
  state.LevelArrays, level n - 1); symplectic_predict(fluid, start, dt, lo, box) and
  symplectic_correct(fluid, start, dt, lo, box) (`start`: level n).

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
  grain_volume, mobilised_volume, alpha): alpha_s of Eq. 17.

Grains (dem/system.py):
- grain_body_forces(grains, dem, tallies) (overwrites force, torque, energy and tallies),
  grain_clear_forces(grains, tallies) (zeroes them) and add_grain_contacts(grains, slabs, rows,
  box, dt, dem, contact_law, tallies, selection) (adds the grain-grain contacts of
  `selection` = dem/params.PairSelection; drivers.EVERY_PAIR: all), which the steppers of
  dem/substeps.py compose;
- bond_forces(grains, bonds, index_of_pid, box, dt, dem, broken_tension);
- wall_contact_forces(grains, walls, wall_rows, last_contact_duration, dt, dem, contact_law,
  tallies, selection);
- grain_first_half(grains, kick_dt, dt, dem, domain_lo, box): kick and drift, returns the
  largest speed; grain_second_half(grains, dt, dem): the closing half-kick.
"""
from ..coupling.drivers import (fluid_porosity, fluid_velocity_laplacian, grain_fluid_fields,
                                grain_fluid_forces, grain_volume_near_fluid, spread_reaction,
                                suspended_fraction_field)
from ..dem.drivers import add_grain_contacts, bond_forces
from ..dem.drivers import body_forces as grain_body_forces
from ..dem.drivers import clear_forces as grain_clear_forces
from ..dem.integrator import first_half as grain_first_half
from ..dem.integrator import second_half as grain_second_half
from ..dem.wall_contacts import wall_contact_forces
from ..sph.drivers import (fluid_pressure, fluid_rates, strain_rate_and_viscosity, viscous_parts,
                           wall_state)
from ..sph.integrators import integrate_fluid, symplectic_correct, symplectic_predict

__all__ = ["fluid_pressure", "fluid_rates", "strain_rate_and_viscosity", "wall_state",
           "viscous_parts",
           "fluid_porosity", "fluid_velocity_laplacian", "grain_fluid_fields", "grain_fluid_forces",
           "spread_reaction", "grain_volume_near_fluid", "suspended_fraction_field",
           "grain_body_forces", "grain_clear_forces",
           "add_grain_contacts", "bond_forces", "wall_contact_forces", "integrate_fluid",
           "symplectic_predict", "symplectic_correct", "grain_first_half", "grain_second_half"]

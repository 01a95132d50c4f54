"""The locally averaged coupling (coupling.model = "averaged"; Robinson, Ramaioli & Luding 2014,
Int. J. Multiphase Flow 59; Sun, Xiao & Sun 2013, J. Comput. Phys. 250): the water carries its
volume fraction eps, fills the pores, and exchanges drag and the pressure-gradient force with
every grain equal and opposite. No bed boundary particles, no displaced-weight correction, no
sheltering: the bed's resistance is the drag (docs/model.md, "The averaged model")."""
import numpy as np

from ..state import FLUID
from .coupler import Coupling
from .laws import POROSITY_MIXTURE


class AveragedCoupling(Coupling):
    """The paper's coupling with the water's equations averaged over the grains' volume."""

    def __init__(self, sim, section, bed_lattice, params):
        # the sand is grains: no bed boundary, no displaced weight, no shelter
        super().__init__(sim, section, None, params._replace(
            displaced_weight=0, bed_shelter=0, porosity_form=POROSITY_MIXTURE))

    def update_fluid_porosity(self) -> None:
        """eps at every SPH particle from the grains at the current positions (the fluid's,
        at t_n and at the predictor's half step)."""
        sim = self.sim
        self.backend.fluid_porosity(self.active, sim.grains.grains.pos, self.volume_fs,
                                    sim.particles.arrays(), self.table.pairs(), sim.nbr.pairs(),
                                    sim.box, sim.sph_params, self.params)

    def _porosity_stale(self) -> bool:
        """The drag takes the water's eps at the grain (eps_bar): no grain sums to take."""
        return False

    def returns_to_fluid(self) -> np.ndarray:
        """Every grain with water in its support, free or fixed, hands its force back: the
        water feels the whole bed through the drag (a fixed grain is a porous obstacle, not a
        wall)."""
        return self.exposed

    def prepare_water(self) -> None:
        """At t = 0: the builders' water (at rest, hydrostatic, on a lattice of spacing dx that
        also fills the pores) takes its fraction: each fluid particle's mass and density become
        eps m and eps rho, so that its volume stays dx^dim and its intrinsic density the
        hydrostatic one."""
        sim = self.sim
        sim.rebuild_neighbours()  # its coupling rebuild brings the state to the host
        self.update_fluid_porosity()
        self.backend.to_host()  # eps, where a device wrote it: the scaling below is NumPy's
        p = sim.particles
        fluid = p.kind == FLUID
        p.mass[fluid] *= p.porosity[fluid]
        p.rho[fluid] *= p.porosity[fluid]
        p.rho_prev[fluid] = p.rho[fluid]

"""Which builder makes each geometry kind: the one place that knows every builder module.

`build_scene` gives the water and its walls (fluid cases), `build_grain_scene` the grains and
their walls (grain and coupled cases); the builder modules below it never import each other
upward (builders <- grain_builders <- coupled_builders, flume_builders)."""
from .builders import Scene, build_channel, build_dam_break, build_tank
from .coupled_builders import (hindered_fluid, hindered_grains, seepage_fluid, seepage_grains,
                               settling_fluid, settling_grains, still_bed_fluid, still_bed_grains)
from .flume_builders import flume_grains, flushing_fluid, wall_jet_fluid
from .grain_builders import (GrainScene, build_bed, build_column_collapse, build_grain_impact,
                             build_incline, check_wall_overlaps)
from .schema import Case

#: geometry kind -> the builder of its water and walls
FLUID_BUILDERS = {"hydrostatic": build_tank, "dam-break": build_dam_break,
                  "channel": build_channel, "settling-grain": settling_fluid,
                  "hindered-settling": hindered_fluid, "still-water-bed": still_bed_fluid,
                  "seepage": seepage_fluid, "wall-jet": wall_jet_fluid,
                  "reservoir-flushing": flushing_fluid}
#: geometry kind -> the builder of its grains
GRAIN_BUILDERS = {"grain-impact": build_grain_impact, "incline": build_incline,
                  "column-collapse": build_column_collapse, "bed": build_bed,
                  "settling-grain": settling_grains, "hindered-settling": hindered_grains,
                  "still-water-bed": still_bed_grains, "seepage": seepage_grains,
                  "wall-jet": flume_grains,
                  "reservoir-flushing": flume_grains}


def build_scene(case: Case) -> Scene:
    """The water, its walls, gates and outflow of a case with fluid."""
    return FLUID_BUILDERS[case.geometry.kind](case)


def build_grain_scene(case: Case) -> GrainScene:
    """The grains and their walls, checked for grains cut into a wall, with the bonds."""
    scene = GRAIN_BUILDERS[case.geometry.kind](case)
    check_wall_overlaps(scene.system)
    if case.bonds.enabled:
        scene.info["bonds_created"] = scene.system.create_bonds(
            case.bonds.tolerance * case.grains.diameter)
    return scene

"""The x stations of a flume case (the gate, the bed, the open end): geometry that the builders,
the gauges and the sweep all read, apart from the builders."""
from .flume_schema import WallJetGeometry


class FlumeLayout:
    """The x stations of a flume, in one place for the fluid, the grains and the gauges."""

    def __init__(self, case):
        g = case.geometry
        self.thick = case.sph.wall_layers * case.sph.dx
        self.depth = g.tank_depth if case.case.dim == 3 else 0.0
        self.gate_x = g.reservoir_length  # the gate's upstream face
        if isinstance(g, WallJetGeometry):
            self.bed_start = g.reservoir_length + self.thick + g.apron_length
            self.bed_end = self.bed_start + g.bed_length
            self.end_x = self.bed_end + g.tail_length
            self.pit_floor = -g.bed_height
        else:
            self.bed_start, self.bed_end = 0.0, g.reservoir_length
            self.end_x = g.reservoir_length + g.downstream_length
            self.pit_floor = 0.0

"""ParaView output: one .vtu (meshio) per particle set and output time, indexed by a .pvd file."""
from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np


def write_points(path: Path, points: np.ndarray, point_data: dict) -> None:
    """Particles as VTK_VERTEX cells with their fields as point data."""
    n = len(points)
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))] if n else []
    mesh = meshio.Mesh(points, cells, point_data={k: np.asarray(v) for k, v in point_data.items()})
    tmp = path.with_name(path.name + ".tmp")
    meshio.write(str(tmp), mesh, file_format="vtu", binary=True, compression=None)
    tmp.replace(path)


class PvdSeries:
    """A ParaView collection (.pvd) listing the .vtu files of one particle set over time."""

    def __init__(self, path: Path, entries: list | None = None):
        self.path = Path(path)
        self.entries = entries or []

    def add(self, time: float, filename: str) -> None:
        self.entries.append((time, filename))
        self.write()

    def truncate(self, last_time: float) -> None:
        self.entries = [(t, f) for t, f in self.entries if t <= last_time]
        self.write()

    def write(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        for t, f in self.entries:
            lines.append(f'    <DataSet timestep="{t:.10g}" group="" part="0" file={quoteattr(f)}/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text("\n".join(lines))
        tmp.replace(self.path)

    @classmethod
    def read(cls, path: Path) -> "PvdSeries":
        import xml.etree.ElementTree as ET

        path = Path(path)
        if not path.exists():
            return cls(path)
        root = ET.parse(path).getroot()
        entries = [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]
        return cls(path, entries)

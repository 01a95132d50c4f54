"""HDF5 checkpoints. Written to a temporary file, then renamed, so a checkpoint cut off halfway
is never taken for a valid one; a file without the `complete` flag is ignored."""
import os
from pathlib import Path

import h5py
import numpy as np

from ..provenance import provenance

FORMAT_VERSION = 1


def write_checkpoint(path: Path, arrays: dict, scalars: dict, case_toml: str) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    with h5py.File(tmp, "w") as f:
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["case_toml"] = case_toml
        for key, value in provenance().items():  # the code that wrote it
            f.attrs[f"sphdem_{key}"] = value
        grp = f.create_group("scalars")
        for k, v in scalars.items():
            grp.attrs[k] = v
        arr = f.create_group("arrays")
        for set_name, fields in arrays.items():
            g = arr.create_group(set_name)
            for k, v in fields.items():
                g.create_dataset(k, data=np.asarray(v))
        f.attrs["complete"] = True
        f.flush()
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def read_checkpoint(path: Path):
    with h5py.File(path, "r") as f:
        if not f.attrs.get("complete", False):
            raise ValueError(f"checkpoint {path} is incomplete")
        scalars = {k: v.item() if hasattr(v, "item") else v for k, v in f["scalars"].attrs.items()}
        arrays = {s: {k: f["arrays"][s][k][()] for k in f["arrays"][s]} for s in f["arrays"]}
        case_toml = f.attrs["case_toml"]
    return arrays, scalars, case_toml


def checkpoint_files(directory: Path) -> list[Path]:
    directory = Path(directory)
    if not directory.exists():
        return []
    return sorted(directory.glob("checkpoint_*.h5"))


def latest_valid_checkpoint(directory: Path):
    """The newest checkpoint that reads back whole, or None."""
    for path in reversed(checkpoint_files(directory)):
        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("complete", False):
                    return path
        except OSError:
            continue
    return None

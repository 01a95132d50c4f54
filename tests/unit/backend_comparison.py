"""What the CUDA backend's tests share: the tolerance and the comparison of two bundles of
arrays (the CPU backend's against the CUDA backend's)."""
import numpy as np

#: a field agrees within this share of its largest value (double precision; the contact
#: kernel's atomic sums are in no fixed order, so they agree to rounding, not bit for bit)
TOLERANCE = 1e-12


def copy_bundle(bundle):
    """A named tuple with each of its arrays copied (the call under test writes the copies)."""
    return type(bundle)(*(np.array(a, copy=True) if isinstance(a, np.ndarray) else a
                          for a in bundle))


def assert_close(a, b, label):
    """Every float array of bundle b within TOLERANCE of a's largest value; the others equal."""
    for name, x, y in zip(a._fields, a, b):
        if not isinstance(x, np.ndarray):
            continue
        if x.dtype.kind == "f":
            scale = max(float(np.abs(x).max(initial=0.0)), 1e-300)
            err = float(np.abs(x - y).max(initial=0.0)) / scale
            assert err <= TOLERANCE, f"{label}: {name} differs by {err:.3g} of its largest value"
        else:
            np.testing.assert_array_equal(x, y, err_msg=f"{label}: {name}")


def watch_copies_back(monkeypatch, mirror, arrays=False) -> list:
    """A list that every to_host() of `mirror` (backends/device.DeviceMirror) is added to from
    now on and, with `arrays`, every host_values of an array a kernel wrote (its shape): what a
    device run brought back to the host."""
    copies_back = []
    to_host, host_values = mirror.to_host, mirror.host_values
    monkeypatch.setattr(mirror, "to_host", lambda: (copies_back.append("to_host"), to_host()))
    if arrays:
        def counted(array):
            entry = mirror.copies.get(id(array))
            if entry is not None and entry[2]:
                copies_back.append(array.shape)
            return host_values(array)
        monkeypatch.setattr(mirror, "host_values", counted)
    return copies_back


#: series.csv columns that are timings, not results
TIMINGS = ("wall_time", "steps_per_second")


def assert_series_close(rows_cpu: dict, rows_gpu: dict) -> None:
    """Two runs' series.csv columns (io.series.read_series_columns): the same rows, every
    column but the timings within TOLERANCE."""
    assert len(rows_cpu["time"]) == len(rows_gpu["time"]) >= 5
    for column, values in rows_cpu.items():
        if column in TIMINGS:
            continue
        np.testing.assert_allclose(rows_gpu[column], values, rtol=TOLERANCE, atol=1e-300,
                                   err_msg=column)

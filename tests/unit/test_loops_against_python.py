"""Every compiled loop of the CPU backend that short runs call, against its own Python (the
brute-force oracle: the same source run by the interpreter, `prange` as `range`). Each call's
arguments are copied before the compiled loop runs, the loop's Python runs on the copies, and
every array the two leave must agree. A loop whose stores Numba's parfor lowering drops (the
Verlet scheme lost its density update that way, docs/architecture.md) fails here. Only the first
calls of each loop are checked: the interpreter is slow."""
import numpy as np
import pytest

import sphdem
from sphdem.backends import cpu
from sphdem.compiled import PerChoice

CALLS_CHECKED = 2
#: arguments that are a loop's own scratch (per-thread sums), not its results
SCRATCH = {"grain_fluid_fields": {9}}


def _copied(value):
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, tuple):
        items = [_copied(v) for v in value]
        return type(value)(*items) if hasattr(value, "_fields") else tuple(items)
    return value


def _arrays(value, name="argument"):
    if isinstance(value, np.ndarray):
        yield name, value
    elif isinstance(value, tuple):
        for field, item in zip(getattr(value, "_fields", range(len(value))), value):
            yield from _arrays(item, f"{name}.{field}")


def _python_of(loop, args):
    if isinstance(loop, PerChoice):
        return loop.make(*loop.choices(*args)).py_func
    return loop.py_func


def _checked(name, loop, calls, differences):
    def run(*args):
        if calls[name] >= CALLS_CHECKED:
            return loop(*args)
        calls[name] += 1
        theirs = _copied(args)
        result = loop(*args)
        expected = _python_of(loop, args)(*theirs)
        for position, (ours, oracle) in enumerate(zip(args, theirs)):
            if position in SCRATCH.get(name, ()):
                continue
            for label, a in _arrays(ours, f"argument {position}"):
                b = dict(_arrays(oracle, f"argument {position}"))[label]
                same = (np.allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True)
                        if a.dtype.kind == "f" else np.array_equal(a, b))
                if not same:
                    differences.append(f"{name}: {label}, {int((a != b).sum())} entries")
        if result is not None and np.isscalar(result):
            if not np.isclose(result, expected, rtol=1e-9, equal_nan=True):
                differences.append(f"{name}: returned {result}, its Python {expected}")
        return result
    return run


RUNS = [("dam-break", ["sph.dx=0.1", "time.scheme=verlet"], 3),
        ("dam-break", ["sph.dx=0.1", "sph.viscous_operator=stress"], 3),
        ("column-collapse", ["case.preset=coarse"], 30)]


@pytest.mark.parametrize("name, overrides, steps", RUNS)
def test_compiled_loops_match_their_python(monkeypatch, threaded_loops, name, overrides, steps):
    """On all of Numba's threads (threaded_loops, also under xdist), so that a race between
    the threads of a loop shows as a difference."""
    calls, differences = {}, []
    for loop_name in cpu.__all__:
        loop = getattr(cpu, loop_name)
        if hasattr(loop, "py_func") or isinstance(loop, PerChoice):
            calls[loop_name] = 0
            monkeypatch.setattr(cpu, loop_name, _checked(loop_name, loop, calls, differences))
    sim = sphdem.Simulation(sphdem.load_case(name, overrides + ["output.progress=false",
                                                                "output.vtk=false"]))
    for _ in range(steps):
        sim.advance()
    checked = {n for n, c in calls.items() if c}
    assert len(checked) >= 6, checked  # the run did call loops through the backend
    assert differences == []

"""What the CUDA backend needs from numba-cuda, apart from its kernels: the import with a clear
error, the particle bodies as device functions, launch sizes, and the copies between host and
device.

On a GPU, a kernel calls the CPU backend's bodies (`@njit(inline="always")` functions of sph/,
neighbors.py, timestep.py) as they are: numba-cuda compiles a CPU dispatcher met in a kernel
as a device function from its Python source, with the laws it calls in turn. The scalar laws
and bodies are therefore written once. Under Numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1,
for tests on machines without a GPU) a kernel is plain Python whose arrays are the
simulator's, which a CPU dispatcher cannot take: `device_body` then gives the body's Python,
with every compiled function it calls replaced by its Python in turn.
"""
import functools
import os
import types
import weakref

import numpy as np

from ..errors import CaseError

#: threads per block of every kernel (a multiple of the warp's 32)
THREADS_PER_BLOCK = 128

INSTALL_HINT = "pip install 'sphdem[cuda]'"


def cuda_module():
    """numba.cuda, or a CaseError that says how to install it."""
    try:
        from numba import cuda
    except ImportError as err:
        raise CaseError(f"run.backend = 'cuda' needs numba-cuda ({err}): {INSTALL_HINT}, or "
                        "set run.backend = 'cpu'") from None
    return cuda


def require_gpu(cuda) -> None:
    """A CaseError that says what to do where no GPU is visible (the simulator passes)."""
    if not simulated() and not cuda.is_available():
        raise CaseError("run.backend = 'cuda': no CUDA GPU is visible (numba.cuda.is_available() "
                        "is False). Run on a machine with an NVIDIA GPU and its driver, set "
                        "run.backend = 'cpu', or set NUMBA_ENABLE_CUDASIM=1 to run the kernels "
                        "on Numba's CUDA simulator (slow: for tests)")


def simulated() -> bool:
    """Whether numba.cuda is Numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1)."""
    return os.environ.get("NUMBA_ENABLE_CUDASIM", "0") == "1"


def _python_of(dispatcher, done: dict):
    """The Python of a compiled function, its globals' compiled functions replaced in turn."""
    if dispatcher in done:
        return done[dispatcher]
    source = dispatcher.py_func
    scope = dict(source.__globals__)
    python = types.FunctionType(source.__code__, scope, source.__name__, source.__defaults__,
                                source.__closure__)
    done[dispatcher] = python
    for name in source.__code__.co_names:
        value = scope.get(name)
        if hasattr(value, "py_func"):
            scope[name] = _python_of(value, done)
    return python


def device_body(body):
    """A CPU body as the kernels call it: itself on a GPU, its Python on the simulator."""
    return _python_of(body, {}) if simulated() else body


def blocks(n: int) -> int:
    """The blocks of THREADS_PER_BLOCK threads that cover n items (at least one)."""
    return max(1, -(-n // THREADS_PER_BLOCK))


class DeviceMirror:
    """The device copies of the host's arrays, kept between calls: the state stays on the
    device from one kernel to the next, and comes back to the host only when host code asks.

    - `device(value)`: value with each NumPy array in it (in bundles and tuples too) replaced
      by its device copy, made at the array's first use (one copy per array, however often the
      bundles hold it); `run` and `reduced` launch a kernel on such copies;
    - `wrote(*arrays)`: the kernels wrote these arrays' copies, so they are newer than the host's;
    - `adopt(host, copy)`: a device array made by kernels becomes the newer copy of a new host
      array (a re-sort's permuted arrays: the host's values are filled at `to_host()`);
    - `to_host()`: copy every newer copy back and forget them all: the host's arrays are the
      state again, and the next kernel copies what it uses anew (host code may now change them);
    - `host_values(array)`: copy that one array back where its copy is newer, and keep the
      copy (the two are equal then: host code may read the array, not change it).
    An array that the host drops (a reorder makes new ones) drops its copy with it."""

    def __init__(self, cuda):
        self.cuda = cuda
        self.copies = {}  # id(host) -> [weak reference to the host array, device copy, newer]

    def _forget(self, key):
        def forget(reference):
            entry = self.copies.get(key)
            if entry is not None and entry[0] is reference:
                del self.copies[key]
        return forget

    def device(self, value):
        if isinstance(value, np.ndarray):
            key = id(value)
            entry = self.copies.get(key)
            if entry is None or entry[0]() is not value:
                entry = [weakref.ref(value, self._forget(key)), self.cuda.to_device(value), False]
                self.copies[key] = entry
            return entry[1]
        if isinstance(value, tuple) and hasattr(value, "_fields"):
            return type(value)(*(self.device(v) for v in value))
        if isinstance(value, tuple):
            return tuple(self.device(v) for v in value)
        return value

    def adopt(self, host: np.ndarray, copy) -> np.ndarray:
        """Make device array `copy` the newer copy of `host` (a new host array whose values
        come from a kernel: `to_host()` fills it); returns `host`."""
        key = id(host)
        self.copies[key] = [weakref.ref(host, self._forget(key)), copy, True]
        return host

    def wrote(self, *written) -> None:
        for host in written:
            self.copies[id(host)][2] = True

    def fresh(self, value):
        """New device copies of an array, or of a named tuple's arrays, not kept (for arrays
        the host changes between kernels, and for reduction outputs)."""
        if isinstance(value, tuple):
            return type(value)(*(self.cuda.to_device(a) for a in value))
        return self.cuda.to_device(value)

    def run(self, kernel, n: int, args, written=()) -> None:
        """Launch `kernel` over n items, one thread each, on the device copies of `args`;
        `written`: the host arrays whose copies it writes."""
        kernel[blocks(n), THREADS_PER_BLOCK](*self.device(args))
        self.wrote(*written)

    def reduced(self, kernel, n: int, args, start) -> np.ndarray:
        """Launch a reduction kernel over n items whose last argument is a small device array
        set to `start`; returns that array's values on the host."""
        out = self.fresh(np.asarray(start))
        kernel[blocks(n), THREADS_PER_BLOCK](*self.device(args), out)
        return out.copy_to_host()

    def first_index(self, kernel, n: int, args) -> int:
        """Launch a check over n items whose last argument takes the smallest failing index
        (an atomic min, from n); returns it, or -1 where no item failed."""
        first = int(self.reduced(kernel, n, args, np.array([n], dtype=np.int64))[0])
        return -1 if first == n else first

    def host_values(self, array: np.ndarray) -> np.ndarray:
        entry = self.copies.get(id(array))
        if entry is not None and entry[0]() is array and entry[2]:
            entry[1].copy_to_host(array)
            entry[2] = False
        return array

    def to_host(self) -> None:
        for reference, copy, newer in self.copies.values():
            host = reference()
            if newer and host is not None:
                copy.copy_to_host(host)
        self.copies.clear()


def on_host(mirror: DeviceMirror, loop):
    """The CPU backend's `loop`, run on the host's arrays once the state is back on them (the
    next kernel copies anew what it uses)."""
    @functools.wraps(loop)
    def run_on_host(*args):
        mirror.to_host()
        return loop(*args)
    return run_on_host


class HostLoops:
    """Every name of the CPU backend's interface, run on the host through `on_host`: the loops
    of a phase that a GPU backend runs on the host (backends.loops_for). `to_host()` brings the
    state back, for the host code of that phase that reads or changes the arrays itself."""

    def __init__(self, mirror: DeviceMirror, cpu_backend):
        self.mirror = mirror
        self.cpu_backend = cpu_backend

    def to_host(self) -> None:
        self.mirror.to_host()

    def __getattr__(self, name):
        loop = on_host(self.mirror, getattr(self.cpu_backend, name))
        setattr(self, name, loop)  # made once per name
        return loop

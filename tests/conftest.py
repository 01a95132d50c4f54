import os

# Numba reads this when it is first imported: the CUDA backend's tests run on Numba's CUDA
# simulator unless the caller asks for the device (NUMBA_ENABLE_CUDASIM=0 on a GPU machine)
os.environ.setdefault("NUMBA_ENABLE_CUDASIM", "1")

import numba  # noqa: E402
import pytest  # noqa: E402

import sphdem  # noqa: E402

#: under pytest-xdist (pyproject.toml: two workers on the CI's two cores) each worker runs its
#: loops on one thread, so that the two workers do not share a core's threads; the loops'
#: thread safety is still tested with every thread (threaded_loops)
XDIST_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if XDIST_WORKER:
    numba.set_num_threads(1)


@pytest.fixture
def threaded_loops():
    """The test's loops on all of Numba's threads (NUMBA_NUM_THREADS), even under xdist."""
    before = numba.get_num_threads()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    yield numba.get_num_threads()
    numba.set_num_threads(before)


def run(name, tmp_path, *overrides, progress=False):
    """Run a built-in case with overrides into a fresh directory; returns (summary, directory)."""
    case = sphdem.load_case(name, list(overrides) + ["output.progress=false"])
    out = tmp_path / name
    count = 1
    while out.exists():  # a test that runs the same case twice gets a directory per run
        count += 1
        out = tmp_path / f"{name}-{count}"
    return sphdem.run_case(case, out), out


@pytest.fixture
def run_case(tmp_path):
    return lambda name, *ov: run(name, tmp_path, *ov)


@pytest.fixture(autouse=True, scope="session")
def _bed_cache(tmp_path_factory):
    """Settled beds go to a cache private to this test session: tests build their own beds
    (and may reuse them within the session), never a user's cached ones."""
    import os

    # one cache for all xdist workers (their base temp's parent is shared; a bed is written
    # atomically, so two workers that deposit the same bed at once both read a whole one)
    root = tmp_path_factory.getbasetemp().parent if XDIST_WORKER else \
        tmp_path_factory.getbasetemp()
    path = root / "bed-cache"
    path.mkdir(exist_ok=True)
    old = os.environ.get("SPHDEM_CACHE_DIR")
    os.environ["SPHDEM_CACHE_DIR"] = str(path)
    yield path
    if old is None:
        os.environ.pop("SPHDEM_CACHE_DIR", None)
    else:
        os.environ["SPHDEM_CACHE_DIR"] = old


@pytest.fixture
def figures_seen():
    """{file name: plotting.figure_contents} of every figure saved while the test runs."""
    from sphdem.app.plotting import FIGURE_OBSERVERS, figure_contents

    seen = {}

    def observe(fig, path):
        seen[path.name] = figure_contents(fig)

    FIGURE_OBSERVERS.append(observe)
    yield seen
    FIGURE_OBSERVERS.remove(observe)

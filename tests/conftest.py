import os

# Numba reads this when it is first imported: the CUDA backend's tests run on Numba's CUDA
# simulator unless the caller asks for the device (NUMBA_ENABLE_CUDASIM=0 on a GPU machine)
os.environ.setdefault("NUMBA_ENABLE_CUDASIM", "1")

import pytest  # noqa: E402

import sphdem  # noqa: E402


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

    path = tmp_path_factory.mktemp("bed-cache")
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

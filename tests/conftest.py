import pytest

import sphdem


def run(name, tmp_path, *overrides, progress=False):
    """Run a built-in case with overrides into a fresh directory; returns (summary, directory)."""
    case = sphdem.load_case(name, list(overrides) + ["output.progress=false"])
    out = tmp_path / name
    return sphdem.run_case(case, out), out


@pytest.fixture
def run_case(tmp_path):
    return lambda name, *ov: run(name, tmp_path, *ov)

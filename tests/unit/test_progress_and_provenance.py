"""The progress display's ETA, and the commit a result names."""
import subprocess
from pathlib import Path

import pytest

from sphdem import progress as progress_module
from sphdem.progress import RATE_WINDOW_SECONDS, Progress
from sphdem.provenance import code_commit, provenance


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_no_eta_before_the_rate_is_known_then_the_rate_of_the_steps_since_the_first(
        monkeypatch, tmp_path):
    """The first step carries the JIT compilation: the ETA is not shown until
    RATE_WINDOW_SECONDS after it, and then it is the time left at the rate since that step."""
    clock = Clock()
    monkeypatch.setattr(progress_module.time, "perf_counter", clock)
    log = tmp_path / "progress.log"
    p = Progress(end_time=10.0, enabled=False, start_time=0.0, log_path=log)
    clock.now += 30.0  # the first step: compilation
    p.update(0.1, 1, 0.1)
    assert p.eta(clock.now, 0.1) is None
    assert "ETA --" in p.line(0.1, 1, 0.1, now=clock.now)
    clock.now += 0.5 * RATE_WINDOW_SECONDS
    p.update(0.2, 2, 0.1)
    assert p.eta(clock.now, 0.2) is None
    clock.now += 2.0 * RATE_WINDOW_SECONDS  # 2.5 windows since the first step, 1.0 s simulated
    p.update(1.1, 11, 0.1)
    expected = (10.0 - 1.1) * (2.5 * RATE_WINDOW_SECONDS) / 1.0
    assert p.eta(clock.now, 1.1) == pytest.approx(expected, rel=1e-12)
    assert f"ETA {expected:.1f} s" in p.line(1.1, 11, 0.1, now=clock.now)
    clock.now += progress_module.LOG_INTERVAL
    p.update(2.0, 20, 0.1)
    p.close()
    lines = log.read_text().splitlines()
    assert lines and "t = 2.0000 / 10 s" in lines[-1] and "step 20" in lines[-1]


def test_the_code_names_the_commit_of_its_checkout():
    """Run from a git checkout (as in CI, a clone with `pip install .`): the commit is HEAD of
    that checkout (setup.py writes it into a built wheel; an editable install reads git)."""
    here = Path(__file__).resolve().parent
    head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode != 0:
        pytest.skip("the tests are not in a git checkout")
    assert code_commit().removesuffix("-dirty") == head.stdout.strip()
    assert provenance()["commit"] == code_commit()


def test_a_run_takes_its_commit_before_it_builds_its_scene(monkeypatch, tmp_path):
    """A bed's deposition can take minutes; an edit made meanwhile must not become the run's
    commit, so the runner asks for the commit before it builds the simulation."""
    import sphdem
    from sphdem import runner

    code_commit.cache_clear()
    known_when_built = []
    build = runner.Simulation

    def watched(case):
        known_when_built.append(code_commit.cache_info().currsize)
        return build(case)

    monkeypatch.setattr(runner, "Simulation", watched)
    case = sphdem.load_case("hydrostatic", ["sph.dx=0.02", "time.max_steps=2",
                                            "output.progress=false"])
    summary = sphdem.run_case(case, tmp_path / "run")
    assert known_when_built == [1]
    assert summary["code"]["commit"] == code_commit()

"""Fuzzing the case files: every mutation of a built-in case ends in a valid short run or in an
error that names a key. Never a traceback, never a hang.

The mutations are drawn from a seeded generator (FUZZ_SEED, FUZZ_COUNT), on top of built-in cases
shrunk so that a valid run is quick. The outcome counts are printed and written to
fuzz_outcomes.json in the test's directory; docs/robustness.md reports them.
"""
import copy
import json
import random
import re
import signal
from collections import Counter

import sphdem
from sphdem.case.schema import CaseError, read_toml
from sphdem.runner import Runner
from sphdem.step import InstabilityError

FUZZ_SEED = 20261213
FUZZ_COUNT = 520
#: a mutation that neither fails nor finishes its short run within this is a hang [s]
HANG_SECONDS = 120

#: built-in cases shrunk so that a valid mutation runs in a fraction of a second
SMALL = {
    "hydrostatic": ["sph.dx=0.03"],
    "dam-break": ["geometry.column_width=0.2", "geometry.column_height=0.4",
                  "geometry.tank_length=0.8", "sph.dx=0.04"],
    "poiseuille": ["sph.dx=0.001"],
    "bingham-poiseuille": ["sph.dx=0.002"],
    "couette": ["sph.dx=0.001"],
    "grain-impact": [],
    "incline": [],
    "column-collapse": ["geometry.column_width=0.012", "geometry.column_height=0.012",
                        "geometry.channel_length=0.04", "bed.max_time=0.3"],
    "bed": ["geometry.bed_length=0.012", "geometry.bed_height=0.006", "grains.diameter=2e-3",
            "bed.max_time=0.3"],
    "settling-grain": ["geometry.tank_width=0.02", "geometry.water_height=0.03",
                       "geometry.release_height=0.02", "sph.dx=0.004"],
    "hindered-settling": ["geometry.box_width=0.006", "geometry.box_height=0.008"],
    "still-water-bed": ["geometry.tank_width=0.012", "geometry.bed_height=0.004",
                        "geometry.water_depth=0.01", "grains.diameter=1e-3", "sph.dx=0.002",
                        "bed.max_time=0.3"],
    "seepage": ["geometry.column_width=0.018", "geometry.bed_height=0.006",
                "geometry.water_height=0.005", "grains.diameter=1e-3", "sph.dx=0.002",
                "bed.max_time=0.3"],
    "wall-jet": ["case.preset=coarse", "geometry.reservoir_length=0.1",
                 "geometry.water_depth=0.06", "geometry.flume_height=0.1",
                 "geometry.gate_lift_height=0.02", "geometry.bed_length=0.04",
                 "geometry.bed_height=0.012", "geometry.tail_length=0.02", "bed.max_time=0.3"],
    "reservoir-flushing": ["case.preset=coarse", "geometry.reservoir_length=0.1",
                           "geometry.sediment_height=0.015", "geometry.water_depth=0.05",
                           "geometry.flume_height=0.1", "geometry.downstream_length=0.05",
                           "bed.max_time=0.3"],
}
#: keys whose growth multiplies the work (particle or grain counts): only invalid values for them
#: (sph.dx too: dropped, it falls back to the full-size case's spacing, minutes of work, and the
#: still-water bed so took more than HANG_SECONDS in a loaded window)
SIZE_KEYS = {"sph.dx", "grains.diameter", "geometry.bed_length", "geometry.bed_height",
             "geometry.bed_depth", "geometry.column_width", "geometry.column_height",
             "geometry.channel_length", "geometry.channel_depth", "bed.max_time",
             "geometry.tank_width", "geometry.tank_depth", "geometry.tank_height",
             "geometry.water_height", "geometry.water_depth", "geometry.box_width",
             "geometry.box_depth", "geometry.box_height", "geometry.volume_fraction",
             "geometry.suspension_height", "geometry.reservoir_length",
             "geometry.flume_height", "geometry.apron_length", "geometry.tail_length",
             "geometry.downstream_length", "geometry.sediment_height", "inflow.alpha_s0",
             "geometry.drop"}
SECTIONS = ("case", "geometry", "fluid", "sph", "rheology", "time", "output", "gravity",
            "grains", "dem", "bonds", "bed", "coupling", "inflow", "presets")
#: an error names a key: a dotted key anywhere, or a section or key heading a line of the list
NAMED_KEY = re.compile(r"\b(" + "|".join(SECTIONS) + r")(\.\w+)+|^\s+(" + "|".join(SECTIONS)
                       + r")\b[\w.]*:|\bunknown case\b", re.MULTILINE)
BAD_VALUES = [0, -1, -1e-3, float("nan"), float("inf"), -float("inf"), 1e30, 1e-30, "text", "",
              [1, 2], {"a": 1}, True, None]


def base_case(name: str) -> dict:
    data = read_toml(name)
    return sphdem.case.schema.apply_overrides(copy.deepcopy(data), SMALL[name])


def leaves(data, prefix=()):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from leaves(value, prefix + (key,))
        else:
            yield prefix + (key,), value


def set_path(data, path, value):
    node = data
    for key in path[:-1]:
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            return
    node[path[-1]] = value


def drop_path(data, path):
    node = data
    for key in path[:-1]:
        node = node.get(key, {})
    if isinstance(node, dict):
        node.pop(path[-1], None)


def mutate(rng: random.Random, data: dict) -> str:
    """Apply one mutation in place; returns what was done (for the failure message)."""
    paths = [p for p, _ in leaves(data)]
    op = rng.choice(["drop", "unknown", "bad", "bad", "scale", "scale", "section", "geometry",
                     "huge"])
    if op == "drop" and paths:
        # a dropped size falls back to its default: the full-size bed, valid but minutes of work
        path = rng.choice([p for p in paths if ".".join(p) not in SIZE_KEYS] or paths)
        drop_path(data, path)
        return f"drop {'.'.join(path)}"
    if op == "unknown":
        section = rng.choice(SECTIONS)
        set_path(data, (section, "bogus_key"), 1.0)
        return f"add {section}.bogus_key"
    if op == "section":
        section = rng.choice(SECTIONS)
        if rng.random() < 0.5:
            data.pop(section, None)
            return f"drop section {section}"
        data[section] = rng.choice(["text", 3, [1], {}])
        return f"section {section} = {data[section]!r}"
    if op == "geometry":
        data["geometry"] = rng.choice([{}, {"kind": "nonexistent"}, {"kind": "incline"},
                                       {"kind": "channel", "half_width": 0.0}])
        return f"geometry = {data['geometry']!r}"
    if op == "huge":
        key, value = rng.choice([("sph.dx", 1e-5), ("grains.diameter", 1e-7),
                                 ("sph.dx", 1e-300)])
        set_path(data, tuple(key.split(".")), value)
        return f"{key} = {value}"
    path = rng.choice(paths) if paths else ("case", "name")
    key = ".".join(path)
    old = dict(leaves(data)).get(path)
    if op == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool) \
            and key not in SIZE_KEYS:
        value = old * rng.choice([10, 0.1, 1000, -1, 0.5])
        if isinstance(old, int):
            value = int(value)
    else:
        value = rng.choice(BAD_VALUES)
    set_path(data, path, value)
    return f"{key} = {value!r}"


class Hang(Exception):
    pass


def _alarm(*_):
    raise Hang()


#: a valid mutation runs this many steps (grains-only: blocks of dem.substeps_per_call
#: sub-steps), through several outputs and a checkpoint, so that a mutation that breaks the
#: physics a few steps in (a NaN, a leak, an escape) shows as a guard's stop or a traceback
VALID_STEPS = 20
RUN_SETTINGS = [f"time.max_steps={VALID_STEPS}", "output.progress=false", "output.vtk=false"]


def fuzz(tmp_path, count, seed=FUZZ_SEED):
    """Run `count` seeded mutations; returns (outcomes, problems): the count of each outcome
    and the label of every mutation that ended in a traceback, a hang, an unnamed error or a
    guard's stop without the time in its message."""
    rng = random.Random(seed)
    names = sphdem.builtin_case_names()
    outcomes = Counter()
    problems = []
    previous = signal.signal(signal.SIGALRM, _alarm)
    try:
        for index in range(count):
            name = rng.choice(names)
            data = base_case(name)
            done = [mutate(rng, data) for _ in range(rng.choice([1, 1, 2, 3]))]
            label = f"#{index} {name}: {'; '.join(done)}"
            signal.alarm(HANG_SECONDS)
            try:
                case = sphdem.load_case(data, RUN_SETTINGS)
                summary = Runner(case, tmp_path / f"m{index}").run()
                ran = summary["steps"] > 0 and summary["status"] in (
                    "completed", "stopped at time.max_steps")
                outcomes["valid run" if ran else "run without a result"] += 1
                if not ran:
                    problems.append(f"{label}: status {summary['status']}")
            except CaseError as err:
                named = NAMED_KEY.search(str(err)) and "Traceback" not in str(err)
                outcomes["named error" if named else "unnamed error"] += 1
                if not named:
                    problems.append(f"{label}: error names no key: {err}")
            except InstabilityError as err:
                # a valid case that the run's guards stopped, with particle, place and time
                outcomes["stopped by a guard"] += 1
                if "t = " not in str(err):
                    problems.append(f"{label}: a guard's stop without the time: {err}")
            except Hang:
                outcomes["hang"] += 1
                problems.append(f"{label}: no result within {HANG_SECONDS} s (a hang)")
            except Exception as err:  # noqa: BLE001 - anything else is a traceback to the user
                outcomes["traceback"] += 1
                problems.append(f"{label}: traceback {type(err).__name__}: {err}")
            finally:
                signal.alarm(0)
    finally:
        signal.signal(signal.SIGALRM, previous)
    return outcomes, problems


def test_fuzzed_cases_run_or_name_the_key(tmp_path, capsys):
    outcomes, problems = fuzz(tmp_path, FUZZ_COUNT)
    (tmp_path / "fuzz_outcomes.json").write_text(json.dumps(outcomes, indent=2))
    with capsys.disabled():
        print(f"\nfuzz: {FUZZ_COUNT} mutations, {dict(outcomes)}")
    assert not problems, "\n".join(problems)
    assert sum(outcomes.values()) == FUZZ_COUNT
    assert outcomes["valid run"] > 0.1 * FUZZ_COUNT and outcomes["named error"] > 0.3 * FUZZ_COUNT


def test_the_fuzz_counts_a_traceback_and_a_run_without_a_result(tmp_path, monkeypatch):
    """The harness itself: an exception from inside a run is counted as a traceback and named,
    not passed as a valid run or lost."""
    real_run = Runner.run
    calls = Counter()

    def flaky_run(self):
        calls["runs"] += 1
        if calls["runs"] == 1:
            raise KeyError("injected")
        return real_run(self)

    monkeypatch.setattr(Runner, "run", flaky_run)
    outcomes, problems = fuzz(tmp_path, 12)
    assert outcomes["traceback"] == 1 and any("KeyError" in p for p in problems)
    assert sum(outcomes.values()) == 12

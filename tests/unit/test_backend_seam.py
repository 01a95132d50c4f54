"""The backend seam (backends/cpu.py): the modules that order the phases, and the helper classes
they own, reach every compiled loop through the backend module, never a loop by its name, so
that a second backend replaces every loop they run."""
import importlib
import inspect
import re

import pytest
from numba.core.registry import CPUDispatcher

from sphdem.backends import cpu
from sphdem.compiled import PerChoice

#: the modules whose own code must call no compiled loop by name
PHASE_MODULES = ["sphdem.step", "sphdem.simulation", "sphdem.dem.system", "sphdem.dem.substeps",
                 "sphdem.coupling.coupler", "sphdem.coupling.averaged"]
#: helper classes (module, class) whose methods must call no compiled loop by name
HELPERS = [("sphdem.dem.contacts", "ContactList"), ("sphdem.dem.contacts", "SlabRows"),
           ("sphdem.dem.wall_contacts", "WallContacts"), ("sphdem.dem.sleep", "AtRest"),
           ("sphdem.neighbors", "NeighborTable")]


def compiled_names(namespace: dict) -> set:
    return {name for name, value in namespace.items()
            if isinstance(value, (CPUDispatcher, PerChoice))}


def direct_calls(source: str, names: set) -> set:
    """The names called as `name(` and not as `backend.name(` / `self.name(` in source."""
    return {name for name in names if re.search(rf"(?<![.\w]){name}\(", source)}


@pytest.mark.parametrize("module_name", PHASE_MODULES)
def test_the_phase_modules_call_no_loop_by_name(module_name):
    module = importlib.import_module(module_name)
    assert direct_calls(inspect.getsource(module), compiled_names(vars(module))) == set()


@pytest.mark.parametrize("module_name, class_name", HELPERS)
def test_the_helper_classes_call_no_loop_by_name(module_name, class_name):
    """A loop that the class's own module defines (or imports) is reached through the backend
    the class was given."""
    module = importlib.import_module(module_name)
    names = compiled_names(vars(module))
    assert direct_calls(inspect.getsource(getattr(module, class_name)), names) == set()


def test_every_name_of_the_interface_is_there():
    missing = [name for name in cpu.__all__ if not callable(getattr(cpu, name, None))]
    assert missing == []
    documented = inspect.getdoc(cpu)
    assert [name for name in cpu.__all__ if f"{name}(" not in documented] == []


def test_a_direct_call_is_caught():
    """The scan's negative control: a call by name is found, one through a module is not."""
    assert direct_calls("x = fill_neighbor_table(a, b)", {"fill_neighbor_table"}) == \
        {"fill_neighbor_table"}
    assert direct_calls("x = backend.fill_neighbor_table(a)", {"fill_neighbor_table"}) == set()

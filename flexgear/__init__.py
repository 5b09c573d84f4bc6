"""flexgear: gearbox dynamics on the Exudyn multibody engine.

The Python API (docs/api.md)::

    import flexgear as fg
    case = fg.load_case("cases/three_speed_gearbox.toml")
    res = fg.simulate(case, model="equivalent", end_time=0.5)
    res["mesh/third/normal"]; res.time; res.to_dataframe(); res.plot_speeds()
    modes = fg.modes(case)
    cmp = fg.bench(case, models=["rigid", "equivalent"])

``import flexgear`` imports nothing heavy: numpy, Exudyn, matplotlib and h5py
are imported inside the functions that need them, ``Result`` on first access.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

# The subpackage flexgear.bench (model comparison) shares its name with the API
# function bench(): it is imported first (it is empty, so cheap), because the first
# import of a subpackage binds it as an attribute of its parent, and that would
# replace the function afterwards.
import flexgear.bench  # noqa: F401  (before the line below, see above)
from flexgear.api import (BenchResult, Modes, bench, interference, layout_figure, load_case, load_result, modes,
                          save_layout_figure, simulate, sweep)
from flexgear.errors import CaseError, FlexgearError, OutputError, SimulationError, SimulationInterrupted

__version__ = "0.1.0"

#: Public names that need numpy, loaded on first access.
_LAZY = {
    "Result": "flexgear.results.result",
    "export_csv": "flexgear.results.result",
}

__all__ = ["__version__", "load_case", "load_result", "simulate", "modes", "bench", "interference", "layout_figure",
           "save_layout_figure", "sweep", "Modes", "BenchResult",
           "CaseError", "FlexgearError", "OutputError", "SimulationError", "SimulationInterrupted", *_LAZY]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from flexgear.results.result import Result, export_csv


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'flexgear' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

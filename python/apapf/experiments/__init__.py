"""The paper's experiments, one module per figure, run by ``apapf experiment NAME``.

Each module in :data:`MODULES` provides ``NAME`` (the sub-command), ``HELP`` (one
line), ``add_arguments(parser)`` and ``run(args) -> int`` (exit code). Experiments
compute with the core through :mod:`apapf` and draw with :mod:`apapf.plotting`.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ._runs import csv_text, out_dir, positive

__all__ = ["MODULES", "csv_text", "load", "out_dir", "positive"]

#: Module names (relative to this package) of the available experiments.
MODULES: list[str] = ["fig7", "fig8", "fig9", "fig10", "fig11"]


def load() -> list[ModuleType]:
    """The experiment modules, imported."""
    return [importlib.import_module(f"{__name__}.{m}") for m in MODULES]

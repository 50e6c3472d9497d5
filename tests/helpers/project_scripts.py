"""The project's stand-alone scripts (``tools/``, ``examples/``), which are files, not
package modules, loaded as modules from their path for the tests. (The benchmarks are the
package ``benchmarks``: tests import them.)"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def load_script(relative: str | Path, register: bool = False) -> ModuleType:
    """The script at ``ROOT / relative`` as a module named after its file.

    With ``register`` it is also put in ``sys.modules`` under that name before it runs (a
    script whose dataclasses look their module up needs it); the caller removes it.
    """
    path = ROOT / relative
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    if register:
        sys.modules[path.stem] = mod
    spec.loader.exec_module(mod)
    return mod

"""The software a result was made with.

The same seed gives the same numbers bit for bit on one machine with one set of libraries;
another version of a library that does the arithmetic (numpy, torch, the physics engine)
may give other bits. Results that the project writes for later comparison (simulated run
folders, generated datasets, checkpoints, benchmark reports) therefore record
:func:`software`, so that two results that differ can be told apart by what made them.
"""

from __future__ import annotations

import platform
from importlib import metadata

__all__ = ["software"]

#: The distributions behind every result: this project and its numerical core.
CORE = ("simcrowd-groupdet", "numpy", "scipy")


def software(*distributions: str) -> dict[str, str]:
    """The Python version, the machine's architecture and the installed version of each
    distribution named (after :data:`CORE`), by distribution name; ``"not installed"``
    for one that is not.

    >>> sorted(software("torch"))[:3]
    ['machine', 'numpy', 'python']
    """
    out = {"python": platform.python_version(), "machine": platform.machine()}
    for name in (*CORE, *(d for d in distributions if d not in CORE)):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out

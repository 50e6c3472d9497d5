"""groupdet eval runs the per-window linear algebra on one thread unless OMP_NUM_THREADS is set."""

import json
import os
import subprocess
import sys

CODE = """
import json, os, sys
from groupdet.commands.eval import _one_thread_per_window
if sys.argv[1] == "torch-first":
    import torch
    _one_thread_per_window()
else:
    _one_thread_per_window()
    import torch
print(json.dumps([torch.get_num_threads(), os.environ.get("OMP_NUM_THREADS")]))
"""


def _threads(order: str, omp: str | None) -> list:
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    if omp is not None:
        env["OMP_NUM_THREADS"] = omp
    out = subprocess.run(
        [sys.executable, "-c", CODE, order], env=env, capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out)


def test_one_thread_whether_torch_is_imported_before_or_after():
    assert _threads("torch-first", None) == [1, None]
    assert _threads("torch-after", None) == [1, "1"]


def test_omp_num_threads_of_the_user_is_kept():
    assert _threads("torch-first", "2") == [2, "2"]

"""The project's benchmarks, run from the repository root as modules:
``python -m benchmarks.NAME`` (e.g. ``python -m benchmarks.sim_to_real --quick --json OUT``).

Shared code lives in ``groupdet`` (the leave-one-scene-out protocol: ``groupdet.loso``) or in
this package (``benchmarks.recipes``: the recipes a benchmark row starts from); no module
here is loaded by its path.
"""

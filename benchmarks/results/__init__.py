"""The recorded benchmark results (JSON, logs) and the scripts that render them:
``python -m benchmarks.results.render_summary``, ``python -m benchmarks.results.render_table``."""

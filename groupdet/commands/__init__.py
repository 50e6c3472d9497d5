"""Sub-commands of the ``groupdet`` command line, one module each (see :mod:`groupdet.cli`)."""

"""Sub-commands of the ``simcrowd`` command line, one module each (see :mod:`simcrowd.cli`)."""

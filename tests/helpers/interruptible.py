"""Child processes that a test stops with Ctrl-C (``SIGINT``).

A shell starts a background job (``pytest ... &``, ``nohup``) with ``SIGINT`` ignored, and
an ignored signal stays ignored in every child: Python then installs no ``KeyboardInterrupt``
handler and a command under test never sees the Ctrl-C the test sends. ``SIGINT_DEFAULT``,
passed to :class:`subprocess.Popen`, gives the child the default disposition first, as a
terminal's foreground job has, so that the test reads the same however it was started.
"""

from __future__ import annotations

import signal


def _sigint_default() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


#: ``subprocess.Popen(..., **SIGINT_DEFAULT)``: the child starts with Ctrl-C's default action.
SIGINT_DEFAULT = {"preexec_fn": _sigint_default}

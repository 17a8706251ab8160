# PYTHON_ARGCOMPLETE_OK
"""The ``drill-twin`` executable's entry point: Ctrl-C before a verb runs ends the process at once.

Until the verb runs (the modules load, the arguments are parsed, numba loads: about a second, longer on a
busy machine) SIGINT keeps its default action: the process ends by SIGINT, which a shell shows as 130, and
nothing has been written. A Python exception there could be lost: a library that imports a C extension can
turn it into an ImportError and carry on without the module. :func:`drill_twin.cli.main.main` hands Ctrl-C
to Python (KeyboardInterrupt, exit 130 after the verb's clean-up) while the verb runs, and back to the
default action when it returns. A SIGINT that the shell ignores (a job started with ``&``) stays ignored."""
import _signal   # the C module (signal.py loads enum first): the default action before any other import

if _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:   # not when the shell ignores it (a job in &)
    _signal.signal(_signal.SIGINT, _signal.SIG_DFL)

from .main import main  # noqa: E402  (the console script's callable)

__all__ = ['main']

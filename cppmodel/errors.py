"""The two kinds of failure a user sees, and how the CLI reports them.

``InputError`` is bad input (a file, a key, a flag): the CLI prints its message, one
sentence naming the file, the key and what is allowed, and exits with status 2.
``SolverUnavailable`` is a solver named in the config that cannot be run here; it is
raised before any model is built and also exits with status 2.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user: the message is one sentence fit to print as it is."""


class SolverUnavailable(InputError):
    """The configured solver is not installed or cannot be started."""


class PlanRejected(RuntimeError):
    """A plan file that must not become a mission (edited, without routes, or failing the checker).

    The CLI prints the message and exits with status 1; no file is written.
    """


class PlanError(RuntimeError):
    """A plan of one of cppmodel's own methods failed the independent checker: a bug.

    (Foreign plans are checked by ``cppmodel evaluate``, which reports their problems.)
    """

"""The one error type for a user's mistake.

:class:`UserError` is what the command line reports as one ``error: ...`` line with exit status 2:
a bad argument, a missing or damaged input, an output it must not replace. Its message names the
file or argument and says what to change. Every other exception is a bug and keeps its traceback.
"""

from __future__ import annotations


class UserError(ValueError):
    """Bad input or a refused output; the message names the problem and the fix."""

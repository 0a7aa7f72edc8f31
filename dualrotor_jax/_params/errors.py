"""The one exception family of refusals: bad input or a bad file.

Every refusal the package raises on purpose is an :class:`InputError` (a
``ValueError``, so ``except ValueError`` keeps working): its message is one line that
names where the problem is (the Python argument, or the file, section and key), the
value and what is allowed. The command line prints exactly that line and exits with
status 2; anything else is an internal error and keeps its traceback.
"""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """A refusal: invalid input or an unusable file; the message is one line."""

"""How a request ends when it does not end with a path: one exception root for the project.

Every exception the project raises is a :class:`PlanningError` (or a subclass): it carries
the :class:`~.codes.ErrorCode` the request is answered with, a one-line message and, when a
limit ended it, which one (:class:`~.codes.Limit`). Callers decide on the code and the
limit, never on the text of the message.

Subclasses whose code is fixed by what they are (a malformed map is always
``INVALID_MAP``) derive from :class:`FixedCodeError` and are raised with a message alone;
they keep their old builtin base (``ValueError``, ``RuntimeError``) as a second base, so
code that catches the builtin still catches them.
"""

from __future__ import annotations

from typing import ClassVar

from .codes import ErrorCode, Limit


class PlanningError(Exception):
    """The root of every project exception: an answer code, a one-line message, a limit.

    Parameters
    ----------
    code : ErrorCode
        What the request is answered with.
    message : str
        One line naming what is wrong (``str(error)`` is this line).
    limit : Limit, optional
        The limit that ended the request, when one did (the time limit, ``max_qubits``...).
    """

    def __init__(self, code: ErrorCode, message: str, limit: Limit | None = None) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.limit = limit


class FixedCodeError(PlanningError):
    """A :class:`PlanningError` whose code is that of its class (:attr:`CODE`)."""

    #: The code every error of this class answers with.
    CODE: ClassVar[ErrorCode] = ErrorCode.UNKNOWN
    #: The limit every error of this class reports (None: no limit is involved).
    LIMIT: ClassVar[Limit | None] = None

    def __init__(self, message: str = "") -> None:
        summary = (type(self).__doc__ or "").strip().split("\n", 1)[0]
        super().__init__(self.CODE, message or summary, self.LIMIT)

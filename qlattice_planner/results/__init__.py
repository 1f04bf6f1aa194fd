"""Typed results every layer shares: error codes and what ran (the quantum accounting).

- :mod:`.codes`       :class:`ErrorCode`, every answer a request can get, with its Nav2 code;
                      :class:`Limit`, which limit ended a request
- :mod:`.errors`      :class:`PlanningError`, the root of every project exception (a code,
                      a one-line message, a limit)
- :mod:`.record`      :func:`as_json`: any typed record as a JSON object, one generic way;
                      :func:`json_meta`, a field's export rules
- :mod:`.accounting`  :class:`Fidelity` and :class:`Accounting`: backends, circuit and
                      simulated width, oracle calls, shots, iterations, classical inputs,
                      summed and maximised from single runs up to whole-map plans

May import: nothing
"""

from .accounting import Accounting, Fidelity
from .codes import ErrorCode, Limit, status_name
from .errors import FixedCodeError, PlanningError
from .record import NOT_IN_JSON, OMIT_IF_NONE, as_json, json_key, json_meta

__all__ = ["NOT_IN_JSON", "OMIT_IF_NONE", "Accounting", "ErrorCode", "Fidelity",
           "FixedCodeError", "Limit", "PlanningError", "as_json", "json_key", "json_meta",
           "status_name"]

"""Classical reference: exhaustive enumeration and A* over the same tables."""

from .astar import SearchResult, astar
from .enumerate import Enumeration, enumerate_sequences, pack_codes, unpack_codes

__all__ = ["Enumeration", "SearchResult", "astar", "enumerate_sequences", "pack_codes",
           "unpack_codes"]

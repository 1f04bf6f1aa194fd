"""The bit order of an in-place P update (:mod:`.layout` says when P is in place).

An in-place update turns every sample's register value ``word`` into its
``target`` one changing bit at a time (:func:`feasible_orders`). The bit
order is searched depth first, lowest bit first, with a budget of
:data:`_ORDER_CHECKS` distinctness tests per step (dead bit sets are
remembered); if that finds none, a second search of the same budget puts first
the bit that settles the most pairwise collision constraints still open
(:func:`_collision_constraints`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import numpy as np

from ...results import FixedCodeError

#: Distinctness tests (one per candidate set of updated bits) the order search
#: of one in-place update may run before it gives up and goes out of place.
_ORDER_CHECKS = 2048
#: Widest sample set whose pairwise collision constraints the order search computes.
_MAX_CONSTRAINT_SAMPLES = 8192


class _OutOfChecksError(FixedCodeError):
    """The order search used up its budget of distinctness tests."""


def feasible_orders(word: np.ndarray, target: np.ndarray, max_orders: int,
                    check_budget: int = _ORDER_CHECKS) -> list[tuple[int, ...]]:
    """In-place bit orders that turn every ``word`` into its ``target``.

    Flipping the bits of a set F to their target values leaves the samples
    distinct or not, whatever the order within F; an order is feasible when
    every prefix set does. First a depth-first search over the changing bits,
    lowest first, skipping sets known to have no feasible completion, with at
    most ``check_budget`` distinctness tests; if that finds nothing, the same
    search guided by the collision constraints (:func:`_collision_constraints`),
    with the same budget.
    """
    diff = word ^ target
    changing = int(np.bitwise_or.reduce(diff)) if diff.size else 0
    bits = [b for b in range(changing.bit_length()) if changing >> b & 1]
    size = word.size
    distinct: dict[int, bool] = {0: True}

    def lowest_first(mask: int) -> list[int]:
        return bits

    def collides(mask: int) -> bool:
        # sorted, equal neighbours: several times faster than np.unique on these sizes
        moved = np.sort(word ^ (diff & mask))
        return bool((moved[1:] == moved[:-1]).any())

    found = _order_search(changing, bits, lowest_first, collides, distinct, max_orders,
                          check_budget)
    if found or size > _MAX_CONSTRAINT_SAMPLES:
        return found
    low, high = _collision_constraints(word, target, changing)

    def most_constraints_met(mask: int) -> list[int]:
        # Bits that settle the most constraints still open go first.
        open_high = high[(high & mask) == 0]
        score = {b: -int(np.count_nonzero(open_high >> b & 1)) for b in bits}
        return sorted(bits, key=lambda b: (score[b], b))

    def violates(mask: int) -> bool:
        return bool((((low & ~mask) == 0) & ((high & mask) == 0)).any())

    return _order_search(changing, bits, most_constraints_met, violates, {0: True}, max_orders,
                         check_budget)


def _order_search(full: int, bits: list[int], candidates: Callable[[int], list[int]],
                  collides: Callable[[int], bool], known: dict[int, bool],
                  max_orders: int, check_budget: int) -> list[tuple[int, ...]]:
    """Depth-first search for chains of bit sets from 0 to ``full`` that never collide.

    ``candidates(mask)`` orders the bits to try next; ``collides(mask)`` tests a
    set (at most ``check_budget`` times; ``known`` remembers the answers).
    """
    dead: set[int] = set()
    found: list[tuple[int, ...]] = []
    checks = 0

    def ok(mask: int) -> bool:
        nonlocal checks
        hit = known.get(mask)
        if hit is None:
            if checks >= check_budget:
                raise _OutOfChecksError
            checks += 1
            hit = known[mask] = not collides(mask)
        return hit

    def search(mask: int, prefix: list[int]) -> bool:
        if mask == full:
            found.append(tuple(prefix))
            return len(found) >= max_orders
        before = len(found)
        for b in candidates(mask):
            nxt = mask | 1 << b
            if nxt == mask or nxt in dead or not ok(nxt):
                continue
            prefix.append(b)
            if search(nxt, prefix):
                return True
            prefix.pop()
        if len(found) == before:
            dead.add(mask)
        return False

    with contextlib.suppress(_OutOfChecksError):  # the budget ran out: what was found so far
        search(0, [])
    return found


def _collision_constraints(word: np.ndarray, target: np.ndarray,
                           changing: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of samples that can collide, as (low, high) bit masks.

    Samples i and j collide at a set F exactly when their words differ only
    inside F (``low`` = word_i ^ word_j within F) and their targets only
    outside F (``high`` = target_i ^ target_j disjoint from F). So an order is
    feasible iff for every pair with disjoint, changing-only differences some
    bit of ``high`` comes before the last bit of ``low``.
    """
    lows, highs = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    chunk = max(1, (1 << 20) // max(1, word.size))
    for i in range(0, word.size - 1, chunk):
        rows = slice(i, min(i + chunk, word.size - 1))
        low = word[rows, None] ^ word[None, :]
        high = target[rows, None] ^ target[None, :]
        upper = np.arange(word.size)[None, :] > np.arange(i, rows.stop)[:, None]
        keep = upper & ((low & high) == 0) & ((low & ~changing) == 0)
        lows.append(low[keep])
        highs.append(high[keep])
    # distinct (low, high) pairs: one int64 key each (both fit in 31 bits) is far cheaper
    # than np.unique over rows
    low_all, high_all = np.concatenate(lows), np.concatenate(highs)
    if low_all.size and max(int(low_all.max()), int(high_all.max())) >= 1 << 31:
        pairs = np.unique(np.stack([low_all, high_all], axis=1), axis=0)
        return pairs[:, 0], pairs[:, 1]
    key = np.unique((low_all << 32) | high_all)
    return key >> 32, key & 0xFFFFFFFF


"""The bit order of an in-place P update (:mod:`.layout` says when P is in place).

An in-place update turns every sample's register value ``word`` into its
``target`` one changing bit at a time (:func:`feasible_orders`). The bit
order is searched depth first, lowest bit first, with a budget of
:data:`_ORDER_CHECKS` distinctness tests per step (dead bit sets are
remembered); if that runs out of its budget without an order, a second search of
the same budget puts first the bit that settles the most pairwise collision
constraints still open (:func:`_collision_constraints`). A first search that
ends within its budget has tried every chain of bit sets (dead sets have no
feasible completion), so when it finds none there is none, and the second search
(which finds only feasible orders) is not run: the same answer without its cost.

The answer is a function of ``(word, target, max_orders, check_budget)`` alone,
so the last :data:`ORDER_CACHE_SIZE` answers are kept keyed by the content of
``word`` and ``target`` (receding-horizon windows in open space repeat the same
update; a Nav2 map's segments search the same few hundred samples again).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from ...results import FixedCodeError

#: Distinctness tests (one per candidate set of updated bits) the order search
#: of one in-place update may run before it gives up and goes out of place.
_ORDER_CHECKS = 2048
#: Widest sample set whose pairwise collision constraints the order search computes.
_MAX_CONSTRAINT_SAMPLES = 8192
#: Answers of :func:`feasible_orders` kept, keyed by the content of their inputs.
ORDER_CACHE_SIZE = 512
_ORDER_CACHE: OrderedDict[bytes, tuple[tuple[int, ...], ...]] = OrderedDict()


class _OutOfChecksError(FixedCodeError):
    """The order search used up its budget of distinctness tests."""


def feasible_orders(word: np.ndarray, target: np.ndarray, max_orders: int,
                    check_budget: int = _ORDER_CHECKS) -> list[tuple[int, ...]]:
    """In-place bit orders that turn every ``word`` into its ``target``.

    Flipping the bits of a set F to their target values leaves the samples
    distinct or not, whatever the order within F; an order is feasible when
    every prefix set does. First a depth-first search over the changing bits,
    lowest first, skipping sets known to have no feasible completion, with at
    most ``check_budget`` distinctness tests; if that runs out of tests without an
    order, the same search guided by the collision constraints
    (:func:`_collision_constraints`), with the same budget. Kept answers are reused
    for inputs of the same content (module doc).
    """
    key = _content_key(word, target, max_orders, check_budget)
    hit = _ORDER_CACHE.get(key)
    if hit is not None:
        _ORDER_CACHE.move_to_end(key)
        return list(hit)
    found = _search_orders(np.asarray(word, dtype=np.int64), np.asarray(target, dtype=np.int64),
                           max_orders, check_budget)
    _ORDER_CACHE[key] = tuple(found)
    if len(_ORDER_CACHE) > ORDER_CACHE_SIZE:
        _ORDER_CACHE.popitem(last=False)
    return found


def _content_key(word: np.ndarray, target: np.ndarray, max_orders: int,
                 check_budget: int) -> bytes:
    """A digest of everything :func:`feasible_orders` answers from."""
    w = np.ascontiguousarray(word, dtype=np.int64)
    t = np.ascontiguousarray(target, dtype=np.int64)
    h = hashlib.blake2b(digest_size=20)
    h.update(np.array([w.size, max_orders, check_budget], dtype=np.int64).tobytes())
    h.update(w.tobytes())
    h.update(t.tobytes())
    return h.digest()


def clear_order_cache() -> None:
    """Forget every kept answer (tests that time or count the search itself)."""
    _ORDER_CACHE.clear()


def _search_orders(word: np.ndarray, target: np.ndarray, max_orders: int,
                   check_budget: int) -> list[tuple[int, ...]]:
    """:func:`feasible_orders` without its cache."""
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

    found, complete = _order_search(changing, bits, lowest_first, collides, distinct,
                                    max_orders, check_budget)
    if found or complete or size > _MAX_CONSTRAINT_SAMPLES:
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
                         check_budget)[0]


def _order_search(full: int, bits: list[int], candidates: Callable[[int], list[int]],
                  collides: Callable[[int], bool], known: dict[int, bool],
                  max_orders: int, check_budget: int) -> tuple[list[tuple[int, ...]], bool]:
    """Depth-first search for chains of bit sets from 0 to ``full`` that never collide.

    ``candidates(mask)`` orders the bits to try next; ``collides(mask)`` tests a
    set (at most ``check_budget`` times; ``known`` remembers the answers). Returns the
    orders found and whether the search ended within its budget (then, with fewer
    than ``max_orders`` found, they are all there are).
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

    try:
        search(0, [])
    except _OutOfChecksError:  # the budget ran out: what was found so far
        return found, False
    return found, True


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


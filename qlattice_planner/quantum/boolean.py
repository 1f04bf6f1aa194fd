"""Boolean functions with don't-cares, synthesised as ESOP cube lists.

The oracle's V, P and C operations are boolean functions of a few register
bits. Only the inputs that can actually occur matter (configurations
reachable from the start by valid primitives); every other input is a
don't-care. A cube cover of disjoint cubes is an exclusive sum of products
(ESOP), so each cube becomes one multi-controlled X onto the target qubit.

Synthesis is a memoised recursion that, at each node, either drops a
variable the function does not depend on (on its care set) or splits on
it, and keeps the cover with the smallest estimated CX cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Estimated CX count of an X gate with k controls, when idle qubits can
#: serve as dirty ancillas (Qiskit's MCX synthesis; see the Aer notes).
_MCX_CX = {0: 0, 1: 1, 2: 6, 3: 14, 4: 20, 5: 28}


def mcx_cost(num_controls: int) -> int:
    """Estimated CX cost of one multi-controlled X."""
    return _MCX_CX.get(num_controls, 8 * num_controls - 12)


@dataclass(frozen=True)
class Cube:
    """A product term: ``literals[v] = value`` for each constrained variable v."""

    literals: tuple[tuple[int, int], ...]

    @property
    def num_literals(self) -> int:
        return len(self.literals)

    def evaluate(self, inputs: np.ndarray) -> np.ndarray:
        """Cube value for each row of integer inputs (variable v = bit v)."""
        out = np.ones(inputs.shape, dtype=bool)
        for var, val in self.literals:
            out &= ((inputs >> var) & 1) == val
        return out


def esop_cost(cubes: list[Cube]) -> int:
    return sum(mcx_cost(c.num_literals) for c in cubes)


def evaluate_esop(cubes: list[Cube], inputs: np.ndarray) -> np.ndarray:
    out = np.zeros(inputs.shape, dtype=bool)
    for c in cubes:
        out ^= c.evaluate(inputs)
    return out


class _Synth:
    """Recursive cover search over functions given as (care, truth) tensors."""

    def __init__(self, node_budget: int) -> None:
        self.budget = node_budget

    def run(self, care: np.ndarray, truth: np.ndarray, n: int) -> list[Cube]:
        care_t = care.reshape((2,) * n) if n else care.reshape(())
        truth_t = truth.reshape((2,) * n) if n else truth.reshape(())
        # numpy reshapes C-order: axis 0 is the most significant bit (variable n-1).
        variables = tuple(range(n - 1, -1, -1))
        self._memo: dict = {}
        cost, cubes = self._solve(care_t, truth_t & care_t, variables)
        return [Cube(tuple(sorted(c))) for c in cubes]

    def _solve(self, care, truth, variables):
        ones = truth.any()
        if not ones:
            return 0, []
        if not (care & ~truth).any():
            return 0, [()]
        key = (variables, care.tobytes(), truth.tobytes())
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        self.budget -= 1
        halves = []
        for axis, var in enumerate(variables):
            c0, c1 = np.take(care, 0, axis), np.take(care, 1, axis)
            t0, t1 = np.take(truth, 0, axis), np.take(truth, 1, axis)
            if not (c0 & c1 & (t0 ^ t1)).any():
                # f does not depend on var on its care set: drop it (no literal).
                rest = variables[:axis] + variables[axis + 1:]
                best = self._solve(c0 | c1, (t0 & c0) | (t1 & c1), rest)
                self._memo[key] = best
                return best
            halves.append((axis, var, c0, c1, t0, t1))
        if self.budget < 0:
            halves = halves[:1]  # out of budget: greedy, split on the first variable
        best = None
        for axis, var, c0, c1, t0, t1 in halves:
            rest = variables[:axis] + variables[axis + 1:]
            cost0, cubes0 = self._solve(c0, t0, rest)
            cost1, cubes1 = self._solve(c1, t1, rest)
            cubes = [c + ((var, 0),) for c in cubes0] + [c + ((var, 1),) for c in cubes1]
            best = _better(best, (_tuple_cost(cubes), cubes))
        self._memo[key] = best
        return best


def _tuple_cost(cubes) -> int:
    return sum(mcx_cost(len(c)) for c in cubes)


def _better(a, b):
    if a is None:
        return (_tuple_cost(b[1]), b[1])
    cb = _tuple_cost(b[1])
    return a if a[0] <= cb else (cb, b[1])


def synthesize(truth: np.ndarray, care: np.ndarray | None = None,
               node_budget: int = 1500) -> list[Cube]:
    """ESOP cubes of a function of n variables given by its truth table.

    Parameters
    ----------
    truth : ndarray of bool, shape (2**n,)
        ``truth[i]`` is f at the input whose bit v is variable v.
    care : ndarray of bool, optional
        Inputs where f matters (default: all). Elsewhere f is a don't-care.
    node_budget : int
        Recursion nodes explored exhaustively before falling back to greedy.

    Returns
    -------
    list of Cube
        XOR of the cubes equals f on every care input.
    """
    truth = np.asarray(truth, dtype=bool)
    size = truth.size
    n = size.bit_length() - 1
    if size != 1 << n:
        raise ValueError(f"truth table length {size} is not a power of two")
    care = np.ones(size, dtype=bool) if care is None else np.asarray(care, dtype=bool)
    cubes = _Synth(node_budget).run(care, truth, n)
    inputs = np.arange(size, dtype=np.int64)
    got = evaluate_esop(cubes, inputs)
    if np.any((got != truth) & care):
        raise AssertionError("ESOP synthesis produced a wrong cover")
    return cubes


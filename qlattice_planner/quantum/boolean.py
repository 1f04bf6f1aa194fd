"""Boolean functions with don't-cares, synthesised as ESOP cube lists.

The oracle's V, P and C operations are boolean functions of a few register
bits. Only the inputs that can actually occur matter (configurations
reachable from the start by valid primitives); every other input is a
don't-care. An exclusive sum of products (ESOP) is an XOR of cubes, so each cube
becomes one multi-controlled X onto the target qubit.

A function is given by its samples: the care inputs and f's value on each.
The care set of an oracle operation is tiny (at most reachable states x
codes) while its variable space is 2^(conf bits + m), so the synthesis works
on the sample arrays alone and never builds a 2^n table. It is a memoised
recursion over (variables left, samples projected onto them). At each node

1. f is constant on its samples: no cube, or one cube with no literal;
2. otherwise the first variable (in the given order; default most
   significant first) that f does not
   depend on over its care set (no two samples that differ in that variable
   alone have different values) is dropped: the samples are projected
   (merged) and no literal is spent on it;
3. if f is 1 on more samples than 0, not-f is covered instead and the
   constant cube (no literal: an X gate, or one more control under a
   parent's literals) is XORed in; fewer samples to separate, fewer cubes;
4. then f is split (Shannon: the v = 0 and v = 1 halves, each with the
   literal). A node with at most ``exhaustive_samples`` samples is split on
   every variable in turn and the cheapest cover by :func:`mcx_cost` is kept,
   for at most ``node_budget`` such nodes; any other node is split greedily on
   its first variable. Exhaustive search is cheap where the samples are few,
   and that is where don't-cares leave the most freedom; wide nodes of large
   oracles would otherwise exhaust the budget on the first subtree searched.

The cover is checked on every sample before it is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..results import FixedCodeError

#: Estimated CX count of an X gate with k controls, when idle qubits can
#: serve as dirty ancillas (Qiskit's MCX synthesis; see the Aer notes).
_MCX_CX = {0: 0, 1: 1, 2: 6, 3: 14, 4: 20, 5: 28}


#: Largest sample count of a node whose every split is tried (see the module doc).
EXHAUSTIVE_SAMPLES = 24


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
        inputs = np.asarray(inputs, dtype=np.int64)
        mask = sum(1 << var for var, _ in self.literals)
        want = sum(val << var for var, val in self.literals)
        value: np.ndarray = (inputs & mask) == want
        return value


def esop_cost(cubes: list[Cube]) -> int:
    return sum(mcx_cost(c.num_literals) for c in cubes)


def evaluate_esop(cubes: list[Cube], inputs: np.ndarray) -> np.ndarray:
    out = np.zeros(np.shape(inputs), dtype=bool)
    for c in cubes:
        out ^= c.evaluate(inputs)
    return out


#: A cube as (variable, value) literals; samples as projected integer inputs.
_Literals = tuple[tuple[int, int], ...]
_Samples = frozenset[int]


class _Synth:
    """The recursion of the module doc on samples as two sets of projected inputs.

    ``ones`` and ``zeros`` hold the care inputs where f is 1 and 0, with every
    bit outside ``variables`` cleared; Python sets beat numpy on the small
    sample sets of most nodes.
    """

    def __init__(self, node_budget: int, exhaustive_samples: int) -> None:
        self.budget = node_budget
        self.exhaustive_samples = exhaustive_samples
        self.memo: dict[tuple[tuple[int, ...], _Samples, _Samples], list[_Literals]] = {}

    def solve(self, ones: _Samples, zeros: _Samples, variables: tuple[int, ...]
              ) -> list[_Literals]:
        """Cubes (literal tuples) of f on its samples; f has both values somewhere."""
        keys = [(variables, ones, zeros)]
        hit = self.memo.get(keys[0])
        if hit is not None:
            return hit
        ones, zeros, reduced = _drop_free_variables(ones, zeros, variables)
        if reduced != variables:
            variables = reduced
            keys.append((variables, ones, zeros))
            hit = self.memo.get(keys[1])
            if hit is not None:
                self.memo[keys[0]] = hit
                return hit
        if len(ones) + len(zeros) <= self.exhaustive_samples and self.budget > 0:
            self.budget -= 1
            splits = variables
        else:
            splits = variables[:1]
        complement = len(zeros) < len(ones)
        if complement:
            ones, zeros = zeros, ones  # cover not-f, then XOR the constant cube
        best: list[_Literals] = []  # the first split always sets it (i == 0 is never pruned)
        best_cost = 0
        for i, var in enumerate(splits):
            bit = 1 << var
            rest = variables[:i] + variables[i + 1:]
            ones1 = frozenset(filter(bit.__and__, ones))
            zeros1 = frozenset(filter(bit.__and__, zeros))
            cubes: list[_Literals] = [c + ((var, 0),) for c in self._half(ones - ones1, zeros - zeros1, rest)]
            if complement:
                cubes.insert(0, ())
            if i and _tuple_cost(cubes) >= best_cost:
                continue  # the v = 1 half only adds cost: this split cannot win
            cubes += [c + ((var, 1),) for c in self._half(frozenset(map(bit.__xor__, ones1)),
                                                          frozenset(map(bit.__xor__, zeros1)),
                                                          rest)]
            if len(splits) == 1:
                best = cubes
                break
            cost = _tuple_cost(cubes)
            if not i or cost < best_cost:
                best, best_cost = cubes, cost
        for key in keys:
            self.memo[key] = best
        return best

    def _half(self, ones: _Samples, zeros: _Samples, variables: tuple[int, ...]
              ) -> list[_Literals]:
        if not ones:
            return []
        if not zeros:
            return [()]
        return self.solve(ones, zeros, variables)


def _drop_free_variables(ones: _Samples, zeros: _Samples, variables: tuple[int, ...]
                         ) -> tuple[_Samples, _Samples, tuple[int, ...]]:
    """Project away, in order, each variable f does not depend on over its samples.

    A variable f depends on stays so after others are dropped, so one pass
    gives what dropping the first free variable and recursing would.
    """
    kept: list[int] = []
    for var in variables:
        bit = 1 << var
        small, big = (ones, zeros) if len(ones) <= len(zeros) else (zeros, ones)
        if not big.isdisjoint(map(bit.__xor__, small)):
            kept.append(var)
            continue
        keep = ~bit
        ones = frozenset(map(keep.__and__, ones))
        zeros = frozenset(map(keep.__and__, zeros))
    return ones, zeros, tuple(kept)


def _tuple_cost(cubes: list[_Literals]) -> int:
    return sum(mcx_cost(len(c)) for c in cubes)


class ConflictingSamplesError(FixedCodeError, ValueError):
    """Two samples give the same input different values: no function fits them."""


def synthesize_samples(inputs: np.ndarray, values: np.ndarray, num_vars: int,
                       variable_order: tuple[int, ...] | None = None, node_budget: int = 1500,
                       exhaustive_samples: int = EXHAUSTIVE_SAMPLES) -> list[Cube]:
    """ESOP cubes of a partial function of ``num_vars`` variables given by samples.

    Parameters
    ----------
    inputs : ndarray of int, shape (s,)
        Care inputs (variable v = bit v); repeats are allowed if they agree.
    values : ndarray of bool, shape (s,)
        f at each input. Every other input is a don't-care.
    num_vars : int
        Number of variables n (inputs must lie below 2**n).
    variable_order : tuple of int, optional
        The variables in the order the recursion tries to drop them and
        splits on them greedily (default: most significant first). The
        caller knows the structure: the oracle puts the code bits first.
    node_budget : int
        Nodes split exhaustively before the search is greedy everywhere.
    exhaustive_samples : int
        Nodes with more samples than this are split greedily.

    Returns
    -------
    list of Cube
        XOR of the cubes equals f on every sample.

    Raises
    ------
    ConflictingSamplesError
        If one input is given both values.
    ValueError
        For inputs out of range, mismatched lengths or an order that is not a
        permutation of the variables.
    """
    inputs = np.asarray(inputs, dtype=np.int64).ravel()
    values = np.asarray(values, dtype=bool).ravel()
    if inputs.shape != values.shape:
        raise ValueError(f"{inputs.size} inputs but {values.size} values")
    if inputs.size and (inputs.min() < 0 or inputs.max() >= 1 << num_vars):
        raise ValueError(f"inputs must lie in [0, 2**{num_vars})")
    keys, first = np.unique(inputs, return_index=True)
    vals = values[first]
    if keys.size != np.unique(inputs * 2 + values).size:
        raise ConflictingSamplesError("an input is given both values")
    ones = frozenset(keys[vals].tolist())
    zeros = frozenset(keys[~vals].tolist())
    if variable_order is None:
        variables = tuple(range(num_vars - 1, -1, -1))
    else:
        variables = tuple(int(v) for v in variable_order)
        if sorted(variables) != list(range(num_vars)):
            raise ValueError(f"variable_order {list(variables)} is not a permutation of "
                             f"0..{num_vars - 1}")
    cubes = _Synth(node_budget, exhaustive_samples)._half(ones, zeros, variables)
    result = [Cube(tuple(sorted(c))) for c in cubes]
    if np.any(evaluate_esop(result, keys) != vals):
        raise AssertionError("ESOP synthesis produced a wrong cover")
    return result


def synthesize(truth: np.ndarray, care: np.ndarray | None = None,
               node_budget: int = 1500,
               exhaustive_samples: int = EXHAUSTIVE_SAMPLES) -> list[Cube]:
    """ESOP cubes of a function of n variables given by its truth table.

    The table is turned into samples (its care inputs) for
    :func:`synthesize_samples`; use that directly for wide functions.

    Parameters
    ----------
    truth : ndarray of bool, shape (2**n,)
        ``truth[i]`` is f at the input whose bit v is variable v.
    care : ndarray of bool, optional
        Inputs where f matters (default: all). Elsewhere f is a don't-care.
    node_budget : int
        Nodes split exhaustively before the search is greedy everywhere.
    exhaustive_samples : int
        Nodes with more samples than this are split greedily.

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
    if care.shape != truth.shape:
        raise ValueError(f"care mask of shape {care.shape} does not match {truth.shape}")
    inputs = np.flatnonzero(care)
    return synthesize_samples(inputs, truth[inputs], n, node_budget=node_budget,
                              exhaustive_samples=exhaustive_samples)

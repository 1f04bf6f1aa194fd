"""Aer noise models of a :class:`~.spec.NoiseSpec`, and readout errors applied exactly.

Depolarizing models act on the circuit transpiled to :data:`BASIS` (``cx`` +
``u``): ``depolarizing_error(P1, 1)`` after every ``u``,
``depolarizing_error(P2, 2)`` after every ``cx``. Other instructions (the
simulator's save instructions, the swaps an MPS simulation routes with) carry
no error.

Readout errors act on measured bits only. Where exact probabilities are saved
instead of measured, :func:`apply_readout` applies the same confusion matrices
to the saved distribution: the distribution a measurement through them would
give, exactly (each bit flips independently of the others).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from .spec import NoiseSpec

#: The gate basis depolarizing models are defined on.
BASIS = ("cx", "u")


def depolarizing_noise_model(spec: NoiseSpec, with_readout: bool = True):
    """Aer NoiseModel of ``depolarizing:P1,P2`` (and ``readout:P`` on every measured qubit)."""
    from qiskit_aer.noise import NoiseModel, ReadoutError, depolarizing_error
    model = NoiseModel(basis_gates=list(BASIS))
    if spec.p1 > 0:
        model.add_all_qubit_quantum_error(depolarizing_error(spec.p1, 1), ["u"])
    if spec.p2 > 0:
        model.add_all_qubit_quantum_error(depolarizing_error(spec.p2, 2), ["cx"])
    if with_readout and spec.readout > 0:
        model.add_all_qubit_readout_error(ReadoutError(readout_matrix(spec.readout)))
    return model


@lru_cache(maxsize=8)
def device_noise_model(name: str):
    """Aer's noise model of a fake device (``NoiseModel.from_backend``: gate errors with
    thermal relaxation, readout errors), built once per device (about 3 s for 127 qubits)."""
    from qiskit_aer.noise import NoiseModel

    from .devices import fake_backend
    return NoiseModel.from_backend(fake_backend(name))


def readout_matrix(p: float) -> np.ndarray:
    """Symmetric confusion matrix: row = prepared bit, column = measured bit."""
    return np.array([[1.0 - p, p], [p, 1.0 - p]])


def device_readout_matrices(backend) -> dict[int, np.ndarray]:
    """Confusion matrix of every physical qubit of a device, as Aer's device noise model
    builds them (``prob_meas1_prep0`` / ``prob_meas0_prep1``, else the measure error)."""
    from qiskit_aer.noise.device.models import basic_device_readout_errors
    return {qubits[0]: np.asarray(error.probabilities, dtype=np.float64)
            for qubits, error in basic_device_readout_errors(target=backend.target)}


def apply_readout(probs: np.ndarray, matrices: Sequence[np.ndarray | None]) -> np.ndarray:
    """The distribution measured through independent per-bit confusion matrices.

    ``probs[..., x]`` is the probability of bitstring x (bit i = ``x >> i & 1``),
    ``matrices[i]`` the confusion matrix of bit i (None: no readout error). Leading
    axes (one row per trajectory) are kept.
    """
    probs = np.asarray(probs, dtype=np.float64)
    k = len(matrices)
    lead = probs.shape[:-1]
    if probs.shape[-1] != 1 << k:
        raise ValueError(f"{probs.shape[-1]} probabilities for {k} bits")
    out = probs.reshape(lead + (2,) * k)
    for i, matrix in enumerate(matrices):
        if matrix is None:
            continue
        axis = len(lead) + k - 1 - i   # C order: the last axis is bit 0
        out = np.moveaxis(np.tensordot(out, matrix, axes=([axis], [0])), -1, axis)
    return out.reshape(probs.shape)

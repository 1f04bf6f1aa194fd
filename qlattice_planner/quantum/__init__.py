"""The quantum side of planning: circuits built from a scenario's lattice tables.

The package owns

- ``boolean``    boolean synthesis: partial functions given by samples as ESOP covers
- ``oracle``     the P/V/C oracle (state machine, in-place bit orders, register
                 layout, gate builder)
- ``grover``     the diffuser and the Grover iteration blocks and circuits
- ``counting``   quantum counting circuits (iterative phase estimation of the Grover
                 operator: how many solutions the oracle marks)
- ``bitsim``     bit-level simulation of classical reversible circuits (the oracle check)
- ``resources``  qubit, gate and CX counts of the oracle and a Grover iteration, the
                 counted circuit as OpenQASM, the bit-level verification
- ``fault_tolerant``  physical estimates (qubits, runtime, code distance, T counts) from
                 Microsoft's resource estimator, offline (optional ``qdk``)

It imports no simulator (Qiskit only, no Qiskit Aer) and no backend: backends,
noise and planning build on it.

May import: results, lattice, scenario, classical
"""

# Velocity-class primitive set of the reference scenario (Grover lattice planning paper).
#
# RECONSTRUCTION: the primitive figure of the source paper is lost. This set was
# reconstructed so that it reproduces every number the paper reports: on the 4x8
# lattice from (0,0,low) to (1,5,any) at depth 3 there are 16 valid sequences,
# T = 4, two 2-primitive trajectories (each ~190 of 1000 shots at t=4) and ten
# 3-primitive ones (~61 each).
#
# Codes 1..n are the entries of each start class in this order; code 0 is the
# implicit null primitive (stay put, cost 0). Swept cells default to the cells
# on the straight segment, cost to the Euclidean length (both in lattice cells).
classes: [low, high]
speeds_mps: {low: 0.5, high: 1.0}   # nominal class speeds, used to time trajectories
primitives:
  low:
    - {dx: 0, dy: 1, to: low}
    - {dx: -1, dy: 1, to: low}
    - {dx: 1, dy: 1, to: low}
    - {dx: 0, dy: 2, to: high}
    - {dx: -1, dy: 2, to: high}
    - {dx: 1, dy: 2, to: high}
  high:
    - {dx: 0, dy: 3, to: high}
    - {dx: -1, dy: 3, to: high}
    - {dx: 1, dy: 3, to: high}
    - {dx: 0, dy: 2, to: low}
    - {dx: -1, dy: 2, to: low}
    - {dx: 1, dy: 2, to: low}

# Reference scenario of the source paper: 4x8 lattice, velocity classes {low, high},
# 7 primitives incl. null per configuration (3 qubits per step), depth 3, no obstacles.
# Expected: 16 valid sequences of 512, T = 4. The primitive set is a RECONSTRUCTION
# (the paper's figure is lost) that reproduces every number the paper reports;
# see ../primitives/paper_velocity.yaml.
name: paper
lattice: {width: 4, height: 8, classes: [low, high]}
primitives: ../primitives/paper_velocity.yaml
start: [0, 0, low]
goals: [[1, 5]]        # any velocity class
depth: 3
obstacles: []

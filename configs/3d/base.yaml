# The seed study's layups as 3D laminated plates (model: 3d; SPEC.md section 6 and README).
# Planform: proportioned after competition monofins, blade 0.8 m long (the paper's first ply,
# l_1 = 0.8 m), a root of 0.24 m (two feet side by side in the foot pocket) widening to 0.72 m
# at x = 0.7 m, the trailing corners cut back to a 0.60 m trailing edge. Ply drops run straight
# across the blade at each ply's length, as in the 2D model. The constituents are the paper's.
model: 3d
fin:
  thickness: 5.8e-3
  material: ply
  planform:
    outline: [[0.0, -0.12], [0.0, 0.12], [0.45, 0.28], [0.7, 0.36], [0.8, 0.30],
              [0.8, -0.30], [0.7, -0.36], [0.45, -0.28]]
materials:
  ply:
    micromechanics:
      rule: mixtures
      fiber_fraction: 0.6
      fiber:  {E: 38.0e9, nu: 0.22, density: 1950}
      matrix: {E: 3.45e9, nu: 0.30, density: 1200}
mesh: {fin_size: 0.02}
modal:
  modes: 8
  media: [vacuum, water]
static: {tip_force: [0.0, -10.0]}
output: results/3d/{name}.h5
swimmer: ../swimmer.yaml                # the swimmer behind the fin (fin swim --self-propelled)
swim:                          # fin swim: the plate in a stream (README, "Swimming")
  speed: 1.0                   # m/s
  kinematics: {phase: -90}     # the kick of the 2D configs: the pitch lagging the heave

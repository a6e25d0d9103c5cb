# The seed study's common data (COMPDYN 2011, Mahiou et al.; SPEC.md sections 1-6).
# Each case file extends this one and gives only its ply stack.
fin:
  thickness: 5.8e-3            # total root thickness e [m], whatever the number of plies
  material: ply
  root: center
  pivot: root-mid
materials:
  ply:                         # glass/epoxy-like constituents of the paper, Vf = 0.6
    micromechanics:
      rule: mixtures
      fiber_fraction: 0.6
      fiber:  {E: 38.0e9, nu: 0.22, density: 1950}
      matrix: {E: 3.45e9, nu: 0.30, density: 1200}
section: plane-strain
water: {density: 1000, sound_speed: 1450}
pool:
  length: 5.0
  depth: 2.0
  boundaries: {top: free, bottom: rigid, left: rigid, right: rigid}
mesh: {fin_size: auto, far_size: 0.1, grading: 0.5}
modal:
  modes: 8
  media: [vacuum, water]
dynamic:
  kinematics: {pitch_amplitude: 40, heave_amplitude: 0.7, phase: 90, frequency: 0.225}
  duration: 10.0
  time_step: 0.01
  scheme: newmark
  start: quasi-static
  save_every: 10
swimmer: swimmer.yaml                # the swimmer behind the fin (fin swim --self-propelled)
swim:                          # fin swim: the fin in a stream (README, "Swimming")
  speed: 1.0                   # m/s
  # The paper's kick with the pitch lagging the heave: the fin then follows its path (at 1 m/s
  # the path is 44.7 deg steep where the fin is at 40 deg). With the pool's phase of +90 deg the
  # fin is pitched against its path and meets the stream at up to 85 deg.
  kinematics: {phase: -90}
output: results/{name}.h5

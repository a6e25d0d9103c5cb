# Bench measurements of two fins laid up from one prepreg (a worked example for fin fit):
# a tap test of each fin clamped at its root in air (the first frequencies, +-0.5 %), and a
# flex test of the 0/90/0 fin (10 N per metre of span on the tip, the case's static: loads).
#   fin fit ../A-3L.yaml tap-test.yaml
# identifies the fibre fraction and the matrix modulus of the plies, shared by both fins,
# and writes A-3L.fitted.yaml and B-3L.fitted.yaml beside this file.
parameters:
  materials.ply.micromechanics.fiber_fraction: {from: 0.40, to: 0.75}
  materials.ply.micromechanics.matrix.E: {from: 1.0e9, to: 6.0e9}
measurements:
  - {medium: vacuum, mode: 1, frequency: 7.55, sigma: 0.04}          # A-3L (the case given)
  - {medium: vacuum, mode: 2, frequency: 24.8, sigma: 0.12}
  - {medium: vacuum, mode: 3, frequency: 63.8, sigma: 0.3}
  - {static: tip, deflection: 0.00773, sigma: 0.00005}
  - {case: ../B-3L.yaml, medium: vacuum, mode: 1, frequency: 4.25, sigma: 0.02}
  - {case: ../B-3L.yaml, medium: vacuum, mode: 2, frequency: 15.2, sigma: 0.08}

# The fin of configs/studies/glide-taper.yaml: a rigid trapezoid gliding at 2 deg.
extends: ../3d/base.yaml
name: glide-taper
materials:
  stiff:
    orthotropic: {E1: 2.4e16, E2: 7.6e15, E3: 7.6e15, G12: 2.9e15, G13: 2.9e15, G23: 3.0e15,
                  nu12: 0.25, nu13: 0.25, nu23: 0.25, density: 1650}
fin:
  material: stiff
  planform: {family: trapezoid, span: 2.0, area: 0.5, taper: 0.5}
  layers:
    - {length: full, angle: 0}
mesh: {fin_size: 0.1}
swim:
  panels: 4
  kinematics: {frequency: 0.0, pitch_amplitude: 2.0, heave_amplitude: 0.0}

# Seed study, family B in 3D (90/0/90/0/90 (first ply spanwise)): 2 plies.
extends: base.yaml
name: B-2L-3d
fin:
  layers:
    - {length: 0.8, angle: 90}
    - {length: 0.6, angle: 0}

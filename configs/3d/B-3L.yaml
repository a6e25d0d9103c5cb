# Seed study, family B in 3D (90/0/90/0/90 (first ply spanwise)): 3 plies.
extends: base.yaml
name: B-3L-3d
fin:
  layers:
    - {length: 0.8, angle: 90}
    - {length: 0.6, angle: 0}
    - {length: 0.5, angle: 90}

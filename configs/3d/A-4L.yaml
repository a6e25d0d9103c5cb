# Seed study, family A in 3D (0/90/0/90/0 (first ply along the fin)): 4 plies.
extends: base.yaml
name: A-4L-3d
fin:
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}
    - {length: 0.5, angle: 0}
    - {length: 0.4, angle: 90}

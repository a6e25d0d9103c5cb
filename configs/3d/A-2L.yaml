# Seed study, family A in 3D (0/90/0/90/0 (first ply along the fin)): 2 plies.
extends: base.yaml
name: A-2L-3d
fin:
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}

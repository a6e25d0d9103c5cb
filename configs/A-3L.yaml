# Seed study, family A (first ply along the fin): 3 plies, 0/90/0 deg.
extends: base.yaml
name: A-3L
fin:
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}
    - {length: 0.5, angle: 0}

# Seed study, family A (first ply along the fin): 2 plies, 0/90 deg.
extends: base.yaml
name: A-2L
fin:
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}

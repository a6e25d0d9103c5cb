# Seed study, family B (first ply spanwise): 2 plies, 90/0 deg.
extends: base.yaml
name: B-2L
fin:
  layers:
    - {length: 0.8, angle: 90}
    - {length: 0.6, angle: 0}

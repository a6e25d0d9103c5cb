# Seed study, family B (first ply spanwise): 5 plies, 90/0/90/0/90 deg.
extends: base.yaml
name: B-5L
fin:
  layers:
    - {length: 0.8, angle: 90}
    - {length: 0.6, angle: 0}
    - {length: 0.5, angle: 90}
    - {length: 0.4, angle: 0}
    - {length: 0.3, angle: 90}

# The fin of the 3D design study (configs/studies/3d-design.yaml, `make design`): a trapezoid of
# the shipped planform's span and area (0.72 m, 0.406 m^2), the seed A-4L stack's first two plies,
# side rails and a centre spine. The study varies the planform's span and taper, the second ply's
# length and angle, the rails' width and whether the spine is there.
extends: base.yaml
name: design-3d
fin:
  planform: {family: trapezoid, span: 0.72, area: 0.406, taper: 0.6}
  layers:
    - {length: full, angle: 0}
    - {length: 0.45, angle: 90}
    - {length: full, angle: 0, rails: 0.05}
    - {length: 0.3, angle: 0, span: [-0.05, 0.05]}

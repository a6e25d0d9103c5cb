# fin optimize, the design loop's check (bench/design.py): a rigid trapezoid (every modulus a
# million times the ply's) of aspect ratio 8 gliding at 2 deg, its taper varied at a fixed span
# (2 m) and area (0.5 m^2). The least induced drag at the lift coefficient is the largest span
# efficiency: lifting-line theory puts the best untwisted trapezoid at a taper of 0.36 (e 0.988),
# the steady lattice at 0.48 (e 0.996; tests/test_planforms.py).
#   fin optimize configs/studies/glide-taper.yaml -o studies/glide-taper
base: glide-taper-base.yaml
analyses: [swim]
optimize:
  variables:
    fin.planform.taper: {from: 0.1, to: 1.0}
  objectives: {span_efficiency: max}
  sampler: tpe
  trials: 16

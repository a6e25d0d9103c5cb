# fin optimize: planform and layup designed together on the 3D plate swimming in the seed kick at
# 1 m/s (`make design`, about 2 minutes on two workers): the most efficient and the most net
# thrust, the tip within a quarter of the fin's length and the plate under 2 kg. Writes the
# Pareto set (pareto.csv), each Pareto fin drawn (pareto-fins.png) and their cases (best/).
#   fin optimize configs/studies/3d-design.yaml -o studies/3d-design
base: ../3d/design.yaml
analyses: [swim]
optimize:
  variables:
    fin.planform.span: {from: 0.6, to: 0.8}
    fin.planform.taper: {from: 0.3, to: 1.0}
    fin.layers[1].length: {from: 0.25, to: 0.5}
    fin.layers[1].angle: {choices: [0, 45, 90]}
    fin.layers[2].rails: {from: 0.02, to: 0.1}
    fin.layers[3].present: {choices: [true, false]}
  objectives: {swim_efficiency: max, swim_net_thrust: max}
  constraints: ["swim_tip_peak <= 0.25 * fin_length", "mass <= 2.0"]
  trials: 24

# fin optimize: the most thrust for the least lift from the 0/90/0 fin's second and third
# plies, with the tip within a fifth of the fin length and the wet f1 above twice the kick.
#   fin optimize configs/studies/A-3L-optimize.yaml -o studies/A-3L-opt
base: ../A-3L.yaml
analyses: [modal, dynamic]
optimize:
  variables:
    fin.layers[1].length: {from: 0.3, to: 0.75}
    fin.layers[2].length: {from: 0.2, to: 0.3}
    fin.layers[1].angle: {choices: [0, 45, 90]}
  objectives: {thrust_mean: max, lift_rms: min}
  constraints: ["tip_peak <= 0.2 * fin_length", "f1_water >= 2 * kick_frequency"]
  trials: 60

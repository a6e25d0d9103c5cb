# fin sweep: how the second ply's length and angle and the kick frequency change the 0/90/0
# fin's wet f1, thrust and lift (3 x 3 x 4 = 36 designs, about a minute on two cores).
#   fin sweep configs/studies/A-3L-sweep.yaml -o studies/A-3L
base: ../A-3L.yaml
vary:
  fin.layers[1].length: [0.5, 0.6, 0.7]   # the third ply is 0.5 m long: a second ply no shorter
  fin.layers[1].angle: [0, 45, 90]
  dynamic.kinematics.frequency: {from: 0.2, to: 0.8, num: 4}
sampling: grid
analyses: [modal, dynamic]

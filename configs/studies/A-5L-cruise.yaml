# fin sweep: the shipped swimmer (configs/swimmer.yaml) propelled by A-5L at its cruising speed
# (swim.speed: self-propelled), the seed kick's frequency swept from 0.15 to 0.35 Hz with its
# amplitudes and phase kept: speed, ankle power and cost of transport against the kick frequency
# (the report's "The swimmer" section: speed against frequency with the iso-power curves, and
# the layups ranked at one ankle power). About 35 s on two cores.
#   fin sweep configs/studies/A-5L-cruise.yaml -o studies/A-5L-cruise
base: ../A-5L.yaml
vary:
  swim.speed: [self-propelled]
  swim.kinematics.frequency: {from: 0.15, to: 0.35, num: 4}
analyses: [swim]

# The swimmer behind the fin, for fin swim with swim.speed: self-propelled (README, "The
# swimmer"). A case takes it with `swimmer: swimmer.yaml` (relative to the case's file), as
# configs/base.yaml and configs/3d/base.yaml do; a key of its own overrides one of these.
#
# Sources (a whole adult swimmer, the fin excluded):
# - Passive drag, the body towed in a streamlined glide, D = k U^2: k = 23.5 N s^2/m^2 over
#   0.9-1.5 m/s (Narita, Nakashima and Takagi 2017, J. Biomech. 54: 123-128, Dp = 23.5 v^2.0,
#   42 trials); k about 25 (Cortesi, Gatta, Carmigniani and Zamparo 2024, J. Sports Sci. Med.
#   23: 17-24, who measure the active drag of a stroking swimmer about 1.5 times the passive).
#   Passive drag is the lower bound of what a kicking body meets.
# - The monofin swimmers measured by Zamparo et al. (2006) cruised at about
#   0.8 m/s, kicking at 0.64 Hz, with a Froude efficiency of 0.76 +- 0.05: a comparison for
#   fin swim's, not a value fitted to.
swimmer:
  drag: {coefficient: 25.0}   # N s^2/m^2: D = 25 U^2, passive
  mass: 75.0                  # kg: an adult swimmer, for the cost of transport per kilogram
  fin_width: 0.51             # m, 2D only: the seed 3D planform's area over its length (0.406 m^2 / 0.8 m),
                              # the width that makes the strip's per-metre forces the blade's

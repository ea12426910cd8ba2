# The default household with 30 hands, one per item: the carrying capacity never binds.
# This is the paper's model (it let the agent carry any number of things); compare a
# run here with one in the default scene to see what the capacity costs.
extends: default
description: The default household with a hand for every item (capacity never binds).
objects:
  hand: [hand3, hand4, hand5, hand6, hand7, hand8, hand9, hand10, hand11, hand12, hand13, hand14, hand15, hand16, hand17, hand18, hand19, hand20, hand21, hand22, hand23, hand24, hand25, hand26, hand27, hand28, hand29, hand30]
init:
  - (free hand3)
  - (free hand4)
  - (free hand5)
  - (free hand6)
  - (free hand7)
  - (free hand8)
  - (free hand9)
  - (free hand10)
  - (free hand11)
  - (free hand12)
  - (free hand13)
  - (free hand14)
  - (free hand15)
  - (free hand16)
  - (free hand17)
  - (free hand18)
  - (free hand19)
  - (free hand20)
  - (free hand21)
  - (free hand22)
  - (free hand23)
  - (free hand24)
  - (free hand25)
  - (free hand26)
  - (free hand27)
  - (free hand28)
  - (free hand29)
  - (free hand30)

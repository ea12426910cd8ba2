# The default house on a messy morning: many things are not where they usually are,
# and the agent starts in the kitchen.
extends: default
description: The default household with items left in other places; the agent starts in the kitchen.
remove:
  - (agent-at bedroom)
  - (at carrot fridge)
  - (at knife counter)
  - (at laptop bed)
  - (at shirt bed)
  - (at duster supply-closet)
  - (at watering-can garden-shed)
  - (at bowl dining-table)
  - (at eggs fridge)
  - (at robot-vacuum charging-dock)
init:
  - (agent-at kitchen)
  - (at carrot pantry-shelf)
  - (at knife cupboard)
  - (at laptop dining-table)
  - (at shirt desk)
  - (at duster wardrobe)
  - (at watering-can supply-closet)
  - (at bowl bed)
  - (at eggs counter)
  - (at robot-vacuum bed)

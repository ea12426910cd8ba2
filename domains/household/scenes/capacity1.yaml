# The default household, but the agent carries one thing at a time.
extends: default
description: The default household with one hand.
remove_objects: [right]
remove:
  - (free right)

# Another floor plan: a compact apartment along one corridor. The bedroom and the
# living room are next to each other, the kitchen opens onto the pantry, and the
# garden (a yard) is reached only through the pantry or the living room.
extends: default
description: A compact apartment; not every room connects directly to every other.
remove:
  - (path bedroom pantry)
  - (path pantry bedroom)
  - (path bedroom garden)
  - (path garden bedroom)
  - (path kitchen garden)
  - (path garden kitchen)
numeric:
  (travel bedroom kitchen): 30
  (travel kitchen bedroom): 30
  (travel bedroom livingroom): 15
  (travel livingroom bedroom): 15
  (travel kitchen livingroom): 20
  (travel livingroom kitchen): 20
  (travel kitchen pantry): 10
  (travel pantry kitchen): 10
  (travel livingroom pantry): 35
  (travel pantry livingroom): 35
  (travel livingroom garden): 40
  (travel garden livingroom): 40
  (travel pantry garden): 25
  (travel garden pantry): 25

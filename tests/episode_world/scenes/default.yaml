description: Apple and carrot in the pantry, the hose in the garden, the agent in the bedroom.
objects:
  room: [bedroom, kitchen, livingroom, pantry, garden]
  thing: [apple, carrot, shirt]
  tool: [hose]
init:
  - (agent_at bedroom)
  - (hand_free)
  - (has_sink kitchen)
  - (obj_at apple pantry)
  - (obj_at carrot pantry)
  - (obj_at hose garden)
  - (obj_at shirt livingroom)
numeric:
  (travel bedroom kitchen): 60
  (travel kitchen bedroom): 60
  (travel bedroom livingroom): 50
  (travel livingroom bedroom): 50
  (travel bedroom pantry): 140
  (travel pantry bedroom): 140
  (travel bedroom garden): 170
  (travel garden bedroom): 170
  (travel kitchen livingroom): 100
  (travel livingroom kitchen): 100
  (travel kitchen pantry): 80
  (travel pantry kitchen): 80
  (travel kitchen garden): 110
  (travel garden kitchen): 110
  (travel livingroom pantry): 90
  (travel pantry livingroom): 90
  (travel livingroom garden): 110
  (travel garden livingroom): 110
  (travel pantry garden): 20
  (travel garden pantry): 20

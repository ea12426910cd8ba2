activities:
  cooking:
    priority: 0.2
    tasks:
      - {id: get_apple, name: Get the apple, goal: ["(obj_at apple kitchen)"]}
      - {id: clean_apple, name: Clean the apple, goal: ["(clean apple)"]}
      - {id: cut_apple, name: Cut the apple, goal: ["(cut apple)"]}
  salad:
    priority: 0.5
    tasks:
      - {id: get_carrot, name: Get the carrot, goal: ["(obj_at carrot kitchen)"]}
      - {id: clean_carrot, name: Clean the carrot, goal: ["(clean carrot)"]}
  gardening:
    priority: 0.8
    tasks:
      - {id: water_garden, name: Water the garden, goal: ["(watered garden)"]}
      - {id: store_hose, name: Put away the hose, goal: ["(obj_at hose pantry)"]}
extra:
  - {id: apple_back, name: Put the apple back, goal: ["(obj_at apple pantry)"], kind: undo}
  - {id: shirt_to_bedroom, name: Bring the shirt to the bedroom, goal: ["(obj_at shirt bedroom)"], kind: context}

# The household task library: the paper's 31 tasks in six activities (each activity's
# order is fixed), and the extra tasks the paper met through context and interruptions.
# A goal is a list of ground atoms that nothing deletes once achieved, so the goal of
# any set of tasks is the conjunction of their goals. agent_busy: false marks the seven
# tasks that run without the agent (it only starts a machine or hands something over).
# priority: how early in a day the activity tends to run (the paper's routine sampler).
activities:
  Cooking:
    priority: 0.8
    tasks:
      - id: get_vegetable
        name: Get a vegetable
        goal: ["(placed carrot counter)"]
      - id: clean_vegetable
        name: Clean the vegetable
        goal: ["(rinsed carrot)"]
      - id: cut_vegetable
        name: Cut the vegetable
        goal: ["(chopped carrot)"]
      - id: cook_vegetable
        name: Cook the vegetable
        goal: ["(cooked carrot)"]
      - id: serve_food
        name: Serve food
        agent_busy: false
        goal: ["(served carrot)"]
      - id: take_out_leftovers
        name: Take out leftover food
        goal: ["(leftovers-stored carrot)"]
  Washing clothes:
    priority: 0.4
    tasks:
      - id: collect_dirty_clothes
        name: Collect dirty clothes
        goal: ["(placed-dirty shirt laundry-basket)", "(placed-dirty trousers laundry-basket)", "(placed-dirty towel laundry-basket)"]
      - id: load_washing_machine
        name: Load dirty clothes in the washing machine
        goal: ["(placed shirt washing-machine)", "(placed trousers washing-machine)", "(placed towel washing-machine)"]
      - id: run_washing_machine
        name: Run the washing machine
        agent_busy: false
        goal: ["(ran-with shirt washing-machine)", "(ran-with trousers washing-machine)", "(ran-with towel washing-machine)"]
      - id: collect_clean_clothes
        name: Collect clean clothes
        goal: ["(laundered shirt)", "(laundered trousers)", "(laundered towel)"]
      - id: dry_clothes
        name: Dry the clean clothes
        agent_busy: false
        goal: ["(ran-with shirt dryer)", "(ran-with trousers dryer)", "(ran-with towel dryer)"]
      - id: iron_clothes
        name: Iron the dry clothes
        goal: ["(ironed shirt)", "(ironed trousers)", "(ironed towel)"]
      - id: fold_clothes
        name: Fold the clothes
        goal: ["(folded shirt)", "(folded trousers)", "(folded towel)"]
      - id: put_away_clothes
        name: Put away the clean clothes
        goal: ["(stored shirt)", "(stored trousers)", "(stored towel)"]
  Cleaning the house:
    priority: 0.5
    tasks:
      - id: collect_cleaning_supplies
        name: Collect cleaning supplies
        goal: ["(picked-up duster)", "(picked-up spray-bottle)"]
      - id: dust_surfaces
        name: Dust the surfaces
        goal: ["(dusted dining-table)", "(dusted desk)"]
      - id: vacuum_floors
        name: Vacuum the floors
        agent_busy: false
        goal: ["(vacuumed livingroom)"]
      - id: put_away_cleaning_supplies
        name: Put away the cleaning supplies
        goal: ["(stored duster)", "(stored spray-bottle)"]
      - id: take_out_trash
        name: Take out the trash
        goal: ["(placed trash-bag garbage-can)"]
  Washing dishes:
    priority: 0.7
    tasks:
      - id: collect_dirty_dishes
        name: Collect dirty dishes
        goal: ["(placed-dirty bowl sink)", "(placed-dirty cup sink)"]
      - id: load_dishwasher
        name: Load dirty dishes in the dishwasher
        goal: ["(placed bowl dishwasher)", "(placed cup dishwasher)"]
      - id: run_dishwasher
        name: Run the dishwasher
        agent_busy: false
        goal: ["(ran-with bowl dishwasher)", "(ran-with cup dishwasher)"]
      - id: put_away_dishes
        name: Put away the clean dishes
        goal: ["(stored bowl)", "(stored cup)"]
  Gardening:
    priority: 0.2
    tasks:
      - id: cut_grass
        name: Cut the grass
        goal: ["(grass-cut garden)"]
      - id: water_plants
        name: Water the plants
        goal: ["(plants-watered garden)"]
      - id: put_away_gardening_tools
        name: Put away the gardening tools
        goal: ["(stored lawn-mower)", "(stored watering-can)"]
  Baking:
    priority: 0.2
    tasks:
      - id: preheat_oven
        name: Preheat the oven
        agent_busy: false
        goal: ["(preheated oven)"]
      - id: prepare_baking_ingredients
        name: Prepare baking ingredients
        goal: ["(placed flour counter)", "(placed eggs counter)", "(placed sugar counter)"]
      - id: pour_batter
        name: Pour the batter into the baking pan
        goal: ["(mixed-in flour baking-pan)", "(mixed-in eggs baking-pan)", "(mixed-in sugar baking-pan)"]
      - id: bake
        name: Bake in the oven
        agent_busy: false
        goal: ["(mixed-in flour baking-pan)", "(mixed-in eggs baking-pan)", "(mixed-in sugar baking-pan)", "(baked baking-pan)"]
      - id: serve_cake
        name: Serve cake
        goal: ["(mixed-in flour baking-pan)", "(mixed-in eggs baking-pan)", "(mixed-in sugar baking-pan)", "(cake-served baking-pan)"]
extra:
  - id: set_up_laptop
    name: Set up the laptop
    kind: context
    description: Put the laptop on the desk and start it, e.g. before an urgent meeting.
    goal: ["(laptop-ready laptop)"]
  - id: prepare_clean_clothes
    name: Prepare clean clothes
    kind: context
    description: Lay out the suit on the bed, e.g. for an urgent meeting.
    goal: ["(laid-out suit)"]
  - id: put_vegetables_back
    name: Put the vegetables back
    kind: undo
    description: Return the vegetable to the fridge when cooking is called off.
    goal: ["(at carrot fridge)"]

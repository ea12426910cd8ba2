# How a household plan runs in VirtualHome (the `virtualhome` executor, optional extra
# `pip install 'aa-framework[virtualhome]'`).
#
# graph     an environment graph shipped with virtualhome-eval (its TrimmedTestScene1
#           graphs), or a path to a graph JSON ({"nodes": [...], "edges": [...]})
# state     which PDDL predicates place things, so the graph can be built from any state
# rooms     PDDL room -> VirtualHome room class; a room the graph lacks is added
# objects   PDDL object -> VirtualHome class, or {class: C, properties: [...]} for a
#           class VirtualHome has no properties for; the executor picks a node of the
#           class in the mapped room (receptacles) or anywhere (items) and adds one if
#           there is none. Every addition is named in the run's notes.
# actions   PDDL action -> VirtualHome script lines; {x} is the action's parameter ?x.
#           A line ending in "?" runs only when needed: [Open]? when the thing is
#           closed, [Close]? when open, [SwitchOn]? when off, [SwitchOff]? when on.
#           [Place] <a> <b> is [PutIn] when b can be opened, [PutBack] (on) otherwise.
#           Containers are opened when needed and left open.
# conditions  PDDL predicate -> graph condition, checked when a step adds such an atom
#           and, for the predicates in `final`, on the final graph:
#           "{0} on|inside {1}", "{0} inside {1}", "{0} on {1}", "held {0}",
#           "agent in {0}", "{0} is STATE" (CLEAN, ON, OFF, OPEN, CLOSED, ...)
graph: TrimmedTestScene1

state:
  agent: agent-at
  room_of: in-room
  at: at
  holding: holding
hands: {left: HOLDS_LH, right: HOLDS_RH}

rooms:
  bedroom: bedroom
  kitchen: dining_room        # TrimmedTestScene1's kitchen furniture stands in its dining room
  livingroom: home_office     # its couch, television and desk make it the living room
  pantry: pantry
  garden: garden

objects:
  # furniture and machines
  fridge: freezer
  counter: kitchen_counter
  sink: sink
  stove: stove
  oven: oven
  cupboard: cupboard
  trash-bin: garbage_can
  dining-table: table
  desk: desk
  charging-dock: {class: charging_dock, properties: [SURFACES]}
  bed: bed
  wardrobe: closet
  laundry-basket: basket_for_clothes
  ironing-board: ironing_board
  supply-closet: closet
  pantry-shelf: {class: shelf, properties: [SURFACES]}
  garden-shed: {class: garden_shed, properties: [CAN_OPEN, CONTAINERS]}
  garbage-can: garbage_can
  washing-machine: washing_machine
  dryer: {class: clothes_dryer, properties: [CAN_OPEN, HAS_SWITCH, CONTAINERS]}
  dishwasher: dishwasher
  # items
  carrot: {class: carrot, properties: [GRABBABLE, EATABLE, CUTTABLE, MOVABLE]}
  tomato: {class: tomato, properties: [GRABBABLE, EATABLE, CUTTABLE, MOVABLE]}
  potato: {class: potato, properties: [GRABBABLE, EATABLE, CUTTABLE, MOVABLE]}
  onion: {class: onion, properties: [GRABBABLE, EATABLE, CUTTABLE, MOVABLE]}
  eggs: {class: egg, properties: [GRABBABLE, EATABLE, MOVABLE]}
  flour: {class: flour, properties: [GRABBABLE, POURABLE, MOVABLE]}
  sugar: {class: sugar, properties: [GRABBABLE, POURABLE, MOVABLE]}
  shirt: clothes_shirt
  trousers: clothes_pants
  towel: towel
  socks: {class: clothes_socks, properties: [GRABBABLE, CLOTHES, MOVABLE]}
  suit: {class: clothes_jacket, properties: [GRABBABLE, HANGABLE, CLOTHES, MOVABLE]}
  plate: plate
  mug: mug
  bowl: bowl
  cup: cup
  knife: knife
  duster: duster
  spray-bottle: cleaning_solution
  iron: iron
  lawn-mower: {class: lawn_mower, properties: [GRABBABLE, HAS_SWITCH, MOVABLE]}
  watering-can: {class: watering_can, properties: [GRABBABLE, RECIPIENT, POURABLE, MOVABLE]}
  frying-pan: fryingpan
  baking-pan: {class: baking_pan, properties: [GRABBABLE, RECIPIENT, MOVABLE]}
  laptop: laptop
  robot-vacuum: vacuum_cleaner
  phone: cellphone
  trash-bag: {class: trash_bag, properties: [GRABBABLE, MOVABLE]}
  book: book

actions:
  go: ["[Walk] <{to}>"]
  pick-up: ["[Walk] <{r}>", "[Open] <{r}>?", "[Grab] <{o}>"]
  put-down: ["[Walk] <{r}>", "[Open] <{r}>?", "[Place] <{o}> <{r}>"]
  put-down-dirty: ["[Walk] <{r}>", "[Open] <{r}>?", "[Place] <{o}> <{r}>"]
  put-away: ["[Walk] <{r}>", "[Open] <{r}>?", "[Place] <{o}> <{r}>"]
  load-washer: ["[Walk] <{m}>", "[Open] <{m}>?", "[PutIn] <{g}> <{m}>"]
  load-dryer: ["[Walk] <{m}>", "[Open] <{m}>?", "[PutIn] <{g}> <{m}>"]
  load-dishwasher: ["[Walk] <{m}>", "[Open] <{m}>?", "[PutIn] <{d}> <{m}>"]
  run-machine: ["[Walk] <{m}>", "[Close] <{m}>?", "[SwitchOn] <{m}>?"]
  unload-washer: ["[Walk] <{m}>", "[SwitchOff] <{m}>?", "[Open] <{m}>?", "[Grab] <{g}>"]
  unload-dryer: ["[Walk] <{m}>", "[SwitchOff] <{m}>?", "[Open] <{m}>?", "[Grab] <{g}>"]
  unload-dishwasher: ["[Walk] <{m}>", "[SwitchOff] <{m}>?", "[Open] <{m}>?", "[Grab] <{d}>"]
  reset-machine: ["[Walk] <{m}>", "[SwitchOff] <{m}>?", "[Open] <{m}>?"]
  rinse-vegetable: ["[Walk] <{r}>", "[Rinse] <{v}>"]
  chop-vegetable: ["[Walk] <{r}>", "[Cut] <{v}>"]
  cook-vegetable: ["[Walk] <{r}>", "[SwitchOn] <{r}>?"]
  plate-food: ["[Walk] <{r}>", "[Grab] <{v}>", "[PutBack] <{v}> <{d}>"]
  serve-food: ["[Walk] <{r}>", "[Place] <{d}> <{r}>"]
  store-leftovers: ["[Walk] <{r}>", "[Open] <{r}>?", "[Grab] <{v}>", "[PutIn] <{v}> <{r}>"]
  spray-surface: ["[Walk] <{r}>", "[Wipe] <{r}>"]
  dust-surface: ["[Walk] <{r}>", "[Wipe] <{r}>"]
  start-robot-vacuum: ["[Walk] <{v}>", "[SwitchOn] <{v}>?"]
  mow-lawn: ["[Walk] <{l}>", "[SwitchOn] <{t}>?"]
  fill-watering-can: ["[Walk] <{r}>"]
  water-plants: ["[Walk] <{l}>"]
  clean-tool: ["[Walk] <{r}>", "[Wash] <{t}>"]
  iron-garment: ["[Walk] <{r}>", "[SwitchOn] <{t}>?"]
  fold-garment: ["[Walk] <{r}>", "[Touch] <{g}>"]
  lay-out-clothes: ["[Walk] <{r}>", "[Place] <{g}> <{r}>"]
  preheat-oven: ["[Walk] <{r}>", "[Close] <{r}>?", "[SwitchOn] <{r}>?"]
  mix-in: ["[Walk] <{r}>", "[Touch] <{i}>"]
  bake: ["[Walk] <{r}>"]
  serve-cake: ["[Walk] <{r}>", "[Place] <{p}> <{r}>"]
  set-up-laptop: ["[Walk] <{r}>", "[SwitchOn] <{g}>?"]

conditions:
  at: "{0} on|inside {1}"
  placed: "{0} on|inside {1}"
  placed-dirty: "{0} on|inside {1}"
  holding: "held {1}"
  agent-at: "agent in {0}"
  rinsed: "{0} is CLEAN"
  preheated: "{0} is ON"
  laptop-ready: "{0} is ON"
final: [at, holding, agent-at]

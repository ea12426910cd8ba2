# The default household: the paper's five rooms and travel times, 21 receptacles,
# 30 items, an agent with two hands that wakes up in the bedroom.
description: >-
  Five rooms with the paper's travel times (seconds), every item in its usual place,
  two hands.
objects:
  room: [kitchen, livingroom, bedroom, pantry, garden]
  hand: [left, right]
  furniture:
    [fridge, counter, sink, stove, oven, cupboard, trash-bin,
     dining-table, desk, charging-dock,
     bed, wardrobe, laundry-basket, ironing-board,
     supply-closet, pantry-shelf,
     garden-shed, garbage-can]
  clothes-washer: [washing-machine]
  clothes-dryer: [dryer]
  dish-washer: [dishwasher]
  vegetable: [carrot, tomato, potato, onion]
  ingredient: [eggs, flour, sugar]
  garment: [shirt, trousers, towel, socks, suit]
  dish: [plate, mug, bowl, cup]
  tool: [knife, duster, spray-bottle, iron, lawn-mower, watering-can]
  cookware: [frying-pan, baking-pan]
  gadget: [laptop, robot-vacuum, phone]
  item: [trash-bag, book]
init:
  # the agent and its hands
  - (agent-at bedroom)
  - (free left)
  - (free right)
  # the floor plan: every room connects to every other (travel times below)
  - (path kitchen livingroom)
  - (path kitchen bedroom)
  - (path kitchen pantry)
  - (path kitchen garden)
  - (path livingroom kitchen)
  - (path livingroom bedroom)
  - (path livingroom pantry)
  - (path livingroom garden)
  - (path bedroom kitchen)
  - (path bedroom livingroom)
  - (path bedroom pantry)
  - (path bedroom garden)
  - (path pantry kitchen)
  - (path pantry livingroom)
  - (path pantry bedroom)
  - (path pantry garden)
  - (path garden kitchen)
  - (path garden livingroom)
  - (path garden bedroom)
  - (path garden pantry)
  # which room each receptacle is in
  - (in-room fridge kitchen)
  - (in-room counter kitchen)
  - (in-room sink kitchen)
  - (in-room stove kitchen)
  - (in-room oven kitchen)
  - (in-room cupboard kitchen)
  - (in-room trash-bin kitchen)
  - (in-room dishwasher kitchen)
  - (in-room dining-table livingroom)
  - (in-room desk livingroom)
  - (in-room charging-dock livingroom)
  - (in-room bed bedroom)
  - (in-room wardrobe bedroom)
  - (in-room laundry-basket bedroom)
  - (in-room ironing-board bedroom)
  - (in-room washing-machine pantry)
  - (in-room dryer pantry)
  - (in-room supply-closet pantry)
  - (in-room pantry-shelf pantry)
  - (in-room garden-shed garden)
  - (in-room garbage-can garden)
  # what receptacles and tools are for
  - (water-source sink)
  - (water-source garden-shed)
  - (worktop counter)
  - (heat-source stove)
  - (is-oven oven)
  - (cold-storage fridge)
  - (dining-spot dining-table)
  - (workspace desk)
  - (ironing-spot ironing-board)
  - (folding-spot bed)
  - (dustable dining-table)
  - (dustable desk)
  - (is-knife knife)
  - (is-iron iron)
  - (is-duster duster)
  - (is-spray spray-bottle)
  - (is-mower lawn-mower)
  - (is-watering-can watering-can)
  - (is-vacuum robot-vacuum)
  - (has-lawn garden)
  - (has-plants garden)
  - (for-cooking frying-pan)
  - (for-baking baking-pan)
  - (for-serving plate)
  - (idle washing-machine)
  - (idle dryer)
  - (idle dishwasher)
  # where things belong
  - (home plate cupboard)
  - (home mug cupboard)
  - (home bowl cupboard)
  - (home cup cupboard)
  - (home knife cupboard)
  - (home frying-pan cupboard)
  - (home baking-pan cupboard)
  - (home shirt wardrobe)
  - (home trousers wardrobe)
  - (home towel wardrobe)
  - (home socks wardrobe)
  - (home suit wardrobe)
  - (home duster supply-closet)
  - (home spray-bottle supply-closet)
  - (home iron supply-closet)
  - (home lawn-mower garden-shed)
  - (home watering-can garden-shed)
  # where things are this morning
  - (at carrot fridge)
  - (at tomato fridge)
  - (at eggs fridge)
  - (at potato pantry-shelf)
  - (at onion pantry-shelf)
  - (at flour pantry-shelf)
  - (at sugar pantry-shelf)
  - (at knife counter)
  - (at towel counter)
  - (at plate cupboard)
  - (at mug cupboard)
  - (at frying-pan cupboard)
  - (at baking-pan cupboard)
  - (at trash-bag trash-bin)
  - (at bowl dining-table)
  - (at cup desk)
  - (at book desk)
  - (at phone desk)
  - (at robot-vacuum charging-dock)
  - (at shirt bed)
  - (at trousers bed)
  - (at laptop bed)
  - (at socks laundry-basket)
  - (at suit wardrobe)
  - (at duster supply-closet)
  - (at spray-bottle supply-closet)
  - (at iron supply-closet)
  - (at lawn-mower garden-shed)
  - (at watering-can garden-shed)
  # clean and where they belong, so ready to be put away again
  - (ready plate)
  - (ready mug)
  - (ready frying-pan)
  - (ready baking-pan)
  - (ready suit)
  - (dirty shirt)
  - (dirty trousers)
  - (dirty towel)
  - (dirty socks)
  - (dirty bowl)
  - (dirty cup)
numeric:
  # the paper's travel times (seconds), both ways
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

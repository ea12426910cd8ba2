; The household of aa-framework: one agent, five rooms, furniture and machines,
; items carried in a limited number of hands. Costs are seconds of the agent's time.
;
; Conventions (see docs/household.md):
; - every action needs the agent in the room where it acts ((agent-at ?l) and the
;   receptacle (in-room ?r ?l));
; - an item is either at one receptacle, held in one hand, on a plate, or used up;
; - task completion is recorded by facts that nothing deletes ("sticky" facts:
;   placed, placed-dirty, picked-up, stored, rinsed, chopped, cooked, served, leftovers-stored,
;   laundered, dried, ironed, folded, ran-with, dusted, vacuumed, grass-cut,
;   plants-watered, mixed-in, baked, cake-served, laptop-ready, laid-out), so the
;   goal of any set of tasks is the conjunction of their goals;
; - machines (clothes-washer, clothes-dryer, dish-washer) are loaded while idle, run, unloaded, and
;   reset to idle, so nothing a plan does leaves a dead end.
(define (domain household)
  (:requirements :strips :typing :negative-preconditions :action-costs)
  (:types
    room hand - object
    receptacle - object
    furniture machine - receptacle
    clothes-washer clothes-dryer dish-washer - machine
    item - object
    vegetable ingredient garment dish tool cookware gadget - item)

  (:predicates
    ; where things are
    (agent-at ?l - room)
    (in-room ?r - receptacle ?l - room)
    (path ?from - room ?to - room)
    (at ?o - item ?r - receptacle)
    (holding ?h - hand ?o - item)
    (free ?h - hand)
    ; static roles (from the scene)
    (home ?o - item ?r - receptacle)
    (water-source ?r - receptacle)
    (worktop ?r - receptacle)
    (heat-source ?r - receptacle)
    (cold-storage ?r - receptacle)
    (dining-spot ?r - receptacle)
    (workspace ?r - receptacle)
    (ironing-spot ?r - receptacle)
    (folding-spot ?r - receptacle)
    (dustable ?r - receptacle)
    (is-oven ?r - receptacle)
    (is-knife ?t - tool)
    (is-iron ?t - tool)
    (is-duster ?t - tool)
    (is-spray ?t - tool)
    (is-mower ?t - tool)
    (is-watering-can ?t - tool)
    (is-vacuum ?g - gadget)
    (for-cooking ?p - cookware)
    (for-baking ?p - cookware)
    (for-serving ?d - dish)
    (has-lawn ?l - room)
    (has-plants ?l - room)
    ; changing state of things
    (dirty ?o - item)
    (wet ?o - garment)
    (idle ?m - machine)
    (filled ?t - tool)
    (sprayed ?r - receptacle)
    (preheated ?r - receptacle)
    (on-plate ?v - vegetable ?d - dish)
    (has-batter ?p - cookware)
    (ready ?o - item)               ; done with and clean: may be put away
    ; sticky facts: task completion
    (placed ?o - item ?r - receptacle)
    (placed-dirty ?o - item ?r - receptacle)   ; put there while it was dirty (collecting laundry, dishes)
    (picked-up ?o - item)
    (stored ?o - item)
    (rinsed ?v - vegetable)
    (chopped ?v - vegetable)
    (cooked ?v - vegetable)
    (served ?v - vegetable)
    (leftovers-stored ?v - vegetable)
    (laundered ?g - garment)
    (dried ?g - garment)
    (ironed ?g - garment)
    (folded ?g - garment)
    (ran-with ?o - item ?m - machine)   ; ?o was inside ?m during a cycle
    (dusted ?r - receptacle)
    (vacuumed ?l - room)
    (grass-cut ?l - room)
    (plants-watered ?l - room)
    (mixed-in ?i - ingredient ?p - cookware)
    (baked ?p - cookware)
    (cake-served ?p - cookware)
    (laptop-ready ?g - gadget)
    (laid-out ?g - garment))

  (:functions
    (travel ?from - room ?to - room) - number
    (total-cost) - number)

  ; ------------------------------------------------------------------ moving and carrying

  (:action go
    :parameters (?from - room ?to - room)
    :precondition (and (agent-at ?from) (path ?from ?to))
    :effect (and (not (agent-at ?from)) (agent-at ?to)
                 (increase (total-cost) (travel ?from ?to))))

  (:action pick-up
    :parameters (?o - item ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (at ?o ?r) (free ?h))
    :effect (and (not (at ?o ?r)) (not (free ?h)) (holding ?h ?o) (picked-up ?o)
                 (increase (total-cost) 5)))

  (:action put-down
    :parameters (?o - item ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (holding ?h ?o))
    :effect (and (not (holding ?h ?o)) (free ?h) (at ?o ?r) (placed ?o ?r)
                 (increase (total-cost) 5)))

  ; the same for a dirty item, recording that it was put there dirty: collecting laundry or
  ; dishes means collecting them before the wash (a separate action, not a conditional
  ; effect of put-down, which slowed the planners' heuristics down)
  (:action put-down-dirty
    :parameters (?o - item ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (holding ?h ?o) (dirty ?o))
    :effect (and (not (holding ?h ?o)) (free ?h) (at ?o ?r) (placed ?o ?r) (placed-dirty ?o ?r)
                 (increase (total-cost) 5)))

  ; putting an item away where it belongs, once it is ready: a tool after its use
  ; (and cleaning), a dish after the dishwasher, a garment once folded
  (:action put-away
    :parameters (?o - item ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (holding ?h ?o) (home ?o ?r)
                       (ready ?o) (not (dirty ?o)))
    :effect (and (not (holding ?h ?o)) (free ?h) (at ?o ?r) (placed ?o ?r) (stored ?o)
                 (increase (total-cost) 8)))

  ; ------------------------------------------------------------------ machines

  (:action load-washer
    :parameters (?g - garment ?m - clothes-washer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (holding ?h ?g) (idle ?m))
    :effect (and (not (holding ?h ?g)) (free ?h) (at ?g ?m) (placed ?g ?m)
                 (increase (total-cost) 10)))

  (:action load-dryer
    :parameters (?g - garment ?m - clothes-dryer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (holding ?h ?g) (idle ?m) (wet ?g))
    :effect (and (not (holding ?h ?g)) (free ?h) (at ?g ?m) (placed ?g ?m)
                 (increase (total-cost) 10)))

  (:action load-dishwasher
    :parameters (?d - dish ?m - dish-washer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (holding ?h ?d) (idle ?m))
    :effect (and (not (holding ?h ?d)) (free ?h) (at ?d ?m) (placed ?d ?m)
                 (increase (total-cost) 8)))

  ; the agent starts a machine with ?o in it (the machine then runs on its own), or, when
  ; it is already running, checks that ?o is in this cycle: since loading needs an idle
  ; machine, whatever is inside a running machine went in before it started.
  ; (ran-with ?o ?m) records that ?o was washed (dried...) in a cycle of ?m; a load of n
  ; things costs n presses.
  (:action run-machine
    :parameters (?m - machine ?o - item ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (at ?o ?m))
    :effect (and (not (idle ?m)) (ran-with ?o ?m)
                 (increase (total-cost) 5)))

  (:action unload-washer
    :parameters (?g - garment ?m - clothes-washer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (at ?g ?m) (not (idle ?m)) (free ?h))
    :effect (and (not (at ?g ?m)) (not (free ?h)) (holding ?h ?g)
                 (not (dirty ?g)) (not (ready ?g)) (wet ?g) (laundered ?g) (ran-with ?g ?m)
                 (increase (total-cost) 10)))

  (:action unload-dryer
    :parameters (?g - garment ?m - clothes-dryer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (at ?g ?m) (not (idle ?m)) (free ?h))
    :effect (and (not (at ?g ?m)) (not (free ?h)) (holding ?h ?g)
                 (not (wet ?g)) (dried ?g) (ran-with ?g ?m)
                 (increase (total-cost) 10)))

  (:action unload-dishwasher
    :parameters (?d - dish ?m - dish-washer ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (at ?d ?m) (not (idle ?m)) (free ?h))
    :effect (and (not (at ?d ?m)) (not (free ?h)) (holding ?h ?d) (not (dirty ?d)) (ready ?d)
                 (ran-with ?d ?m)
                 (increase (total-cost) 8)))

  ; open the door after a cycle, ready for the next load
  ; (a second cycle costs the agent more than loading everything at once)
  (:action reset-machine
    :parameters (?m - machine ?l - room)
    :precondition (and (agent-at ?l) (in-room ?m ?l) (not (idle ?m)))
    :effect (and (idle ?m) (increase (total-cost) 30)))

  ; ------------------------------------------------------------------ cooking

  (:action rinse-vegetable
    :parameters (?v - vegetable ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (water-source ?r) (holding ?h ?v))
    :effect (and (rinsed ?v) (increase (total-cost) 30)))

  (:action chop-vegetable
    :parameters (?v - vegetable ?r - furniture ?k - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (worktop ?r) (at ?v ?r) (rinsed ?v)
                       (is-knife ?k) (holding ?h ?k))
    :effect (and (chopped ?v) (ready ?k) (increase (total-cost) 60)))

  (:action cook-vegetable
    :parameters (?v - vegetable ?p - cookware ?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (heat-source ?r) (at ?v ?r) (at ?p ?r)
                       (for-cooking ?p) (chopped ?v))
    :effect (and (cooked ?v) (increase (total-cost) 240)))

  (:action plate-food
    :parameters (?v - vegetable ?d - dish ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (at ?v ?r) (cooked ?v) (holding ?h ?d)
                       (for-serving ?d) (not (dirty ?d)))
    :effect (and (not (at ?v ?r)) (on-plate ?v ?d) (increase (total-cost) 15)))

  (:action serve-food
    :parameters (?v - vegetable ?d - dish ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (dining-spot ?r) (holding ?h ?d)
                       (on-plate ?v ?d))
    :effect (and (not (holding ?h ?d)) (free ?h) (at ?d ?r) (served ?v)
                 (increase (total-cost) 10)))

  ; the food goes into the fridge, the plate is left dirty in the agent's hand
  (:action store-leftovers
    :parameters (?v - vegetable ?d - dish ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (cold-storage ?r) (holding ?h ?d)
                       (on-plate ?v ?d) (served ?v))
    :effect (and (not (on-plate ?v ?d)) (at ?v ?r) (dirty ?d) (not (ready ?d))
                 (leftovers-stored ?v)
                 (increase (total-cost) 15)))

  ; ------------------------------------------------------------------ cleaning

  (:action spray-surface
    :parameters (?r - furniture ?s - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (dustable ?r) (is-spray ?s) (holding ?h ?s))
    :effect (and (sprayed ?r) (ready ?s) (increase (total-cost) 10)))

  (:action dust-surface
    :parameters (?r - furniture ?t - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (sprayed ?r) (is-duster ?t) (holding ?h ?t))
    :effect (and (dusted ?r) (not (sprayed ?r)) (ready ?t) (increase (total-cost) 45)))

  ; the robot vacuum cleans the floor of the room it is in, without the agent
  (:action start-robot-vacuum
    :parameters (?v - gadget ?r - receptacle ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (is-vacuum ?v) (at ?v ?r))
    :effect (and (vacuumed ?l) (increase (total-cost) 10)))

  ; ------------------------------------------------------------------ gardening

  (:action mow-lawn
    :parameters (?t - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (has-lawn ?l) (is-mower ?t) (holding ?h ?t))
    :effect (and (grass-cut ?l) (dirty ?t) (ready ?t) (increase (total-cost) 300)))

  (:action fill-watering-can
    :parameters (?t - tool ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (water-source ?r) (is-watering-can ?t)
                       (holding ?h ?t))
    :effect (and (filled ?t) (increase (total-cost) 30)))

  (:action water-plants
    :parameters (?t - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (has-plants ?l) (filled ?t) (holding ?h ?t))
    :effect (and (plants-watered ?l) (not (filled ?t)) (ready ?t) (increase (total-cost) 120)))

  ; tools that got dirty (the mower) are cleaned at a water source before they go home
  (:action clean-tool
    :parameters (?t - tool ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (water-source ?r) (holding ?h ?t) (dirty ?t))
    :effect (and (not (dirty ?t)) (increase (total-cost) 40)))

  ; ------------------------------------------------------------------ laundry

  (:action iron-garment
    :parameters (?g - garment ?r - furniture ?t - tool ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (ironing-spot ?r) (at ?g ?r) (dried ?g)
                       (is-iron ?t) (holding ?h ?t))
    :effect (and (ironed ?g) (ready ?t) (increase (total-cost) 120)))

  (:action fold-garment
    :parameters (?g - garment ?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (folding-spot ?r) (at ?g ?r) (ironed ?g))
    :effect (and (folded ?g) (ready ?g) (increase (total-cost) 30)))

  (:action lay-out-clothes
    :parameters (?g - garment ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (folding-spot ?r) (holding ?h ?g)
                       (not (dirty ?g)) (not (wet ?g)))
    :effect (and (not (holding ?h ?g)) (free ?h) (at ?g ?r) (laid-out ?g)
                 (increase (total-cost) 20)))

  ; ------------------------------------------------------------------ baking

  (:action preheat-oven
    :parameters (?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (is-oven ?r))
    :effect (and (preheated ?r) (increase (total-cost) 10)))

  ; an ingredient on the worktop goes into the pan there (and is used up); not into a cake
  ; that is already baked (the Bake task's goal names the ingredients, so a plan mixes
  ; them all in first)
  (:action mix-in
    :parameters (?i - ingredient ?p - cookware ?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (worktop ?r) (at ?i ?r) (at ?p ?r)
                       (for-baking ?p) (not (baked ?p)))
    :effect (and (not (at ?i ?r)) (mixed-in ?i ?p) (has-batter ?p)
                 (increase (total-cost) 30)))

  (:action bake
    :parameters (?p - cookware ?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (is-oven ?r) (preheated ?r) (at ?p ?r)
                       (has-batter ?p))
    :effect (and (baked ?p) (increase (total-cost) 15)))

  (:action serve-cake
    :parameters (?p - cookware ?r - furniture ?h - hand ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (dining-spot ?r) (holding ?h ?p) (baked ?p))
    :effect (and (not (holding ?h ?p)) (free ?h) (at ?p ?r) (cake-served ?p)
                 (increase (total-cost) 20)))

  ; ------------------------------------------------------------------ work

  (:action set-up-laptop
    :parameters (?g - gadget ?r - furniture ?l - room)
    :precondition (and (agent-at ?l) (in-room ?r ?l) (workspace ?r) (at ?g ?r))
    :effect (and (laptop-ready ?g) (increase (total-cost) 60)))
)

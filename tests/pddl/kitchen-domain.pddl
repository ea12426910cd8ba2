; A small household world: one agent with one hand, rooms with travel times (seconds).
(define (domain kitchen)
  (:requirements :strips :typing :negative-preconditions :action-costs)
  (:types room item)
  (:predicates
    (agent-at ?r - room)
    (at ?i - item ?r - room)
    (holding ?i - item)
    (hand-free)
    (clean ?i - item)
    (has-sink ?r - room))
  (:functions
    (travel ?from ?to - room) - number
    (total-cost) - number)
  (:action walk
    :parameters (?from ?to - room)
    :precondition (and (agent-at ?from) (not (agent-at ?to)))
    :effect (and (not (agent-at ?from)) (agent-at ?to) (increase (total-cost) (travel ?from ?to))))
  (:action pick
    :parameters (?i - item ?r - room)
    :precondition (and (agent-at ?r) (at ?i ?r) (hand-free))
    :effect (and (not (at ?i ?r)) (not (hand-free)) (holding ?i) (increase (total-cost) 2)))
  (:action place
    :parameters (?i - item ?r - room)
    :precondition (and (agent-at ?r) (holding ?i))
    :effect (and (at ?i ?r) (hand-free) (not (holding ?i)) (increase (total-cost) 2)))
  (:action wash
    :parameters (?i - item ?r - room)
    :precondition (and (agent-at ?r) (holding ?i) (has-sink ?r))
    :effect (and (clean ?i) (increase (total-cost) 10))))

; A small world for the executor and episode tests: rooms, things, one hand.
; It uses what household domains use: types, negative preconditions, equality,
; forall with when, and action costs from static travel times.
(define (domain miniworld)
  (:requirements :strips :typing :negative-preconditions :equality
                 :conditional-effects :universal-preconditions :action-costs)
  (:types room thing - object
          tool - thing)
  (:predicates (agent_at ?r - room) (obj_at ?o - thing ?r - room) (holding ?o - thing)
               (hand_free) (clean ?o - thing) (cut ?o - thing) (has_sink ?r - room)
               (watered ?r - room))
  (:functions (travel ?a ?b - room) (total-cost))
  (:action move
    :parameters (?from ?to - room)
    :precondition (and (agent_at ?from) (not (= ?from ?to)))
    :effect (and (not (agent_at ?from)) (agent_at ?to) (increase (total-cost) (travel ?from ?to))))
  (:action pickup
    :parameters (?o - thing ?r - room)
    :precondition (and (agent_at ?r) (obj_at ?o ?r) (hand_free))
    :effect (and (holding ?o) (not (obj_at ?o ?r)) (not (hand_free)) (increase (total-cost) 5)))
  (:action drop
    :parameters (?o - thing ?r - room)
    :precondition (and (agent_at ?r) (holding ?o))
    :effect (and (obj_at ?o ?r) (not (holding ?o)) (hand_free) (increase (total-cost) 5)))
  (:action wash_all
    :parameters (?r - room)
    :precondition (and (agent_at ?r) (has_sink ?r) (hand_free))
    :effect (and (forall (?o - thing) (when (obj_at ?o ?r) (clean ?o))) (increase (total-cost) 20)))
  (:action cut
    :parameters (?o - thing ?r - room)
    :precondition (and (agent_at ?r) (obj_at ?o ?r) (clean ?o) (not (cut ?o)))
    :effect (and (cut ?o) (increase (total-cost) 10)))
  (:action water
    :parameters (?h - tool ?r - room)
    :precondition (and (agent_at ?r) (holding ?h))
    :effect (and (watered ?r) (increase (total-cost) 30)))
)

; Disjunctive preconditions and action costs: coffee needs either milk or cream.
(define (domain breakfast)
  (:requirements :strips :typing :disjunctive-preconditions :negative-preconditions :action-costs)
  (:types ingredient drink)
  (:predicates (have ?i - ingredient) (made ?d - drink) (dairy ?i - ingredient) (sweet ?i - ingredient) (sweetened ?d - drink))
  (:functions (total-cost) - number)
  (:action fetch
    :parameters (?i - ingredient)
    :precondition (not (have ?i))
    :effect (and (have ?i) (increase (total-cost) 3)))
  (:action brew
    :parameters (?d - drink)
    :precondition (or (exists (?i - ingredient) (and (have ?i) (dairy ?i))) (made ?d))
    :effect (and (made ?d) (increase (total-cost) 5)))
  (:action sweeten
    :parameters (?d - drink ?i - ingredient)
    :precondition (and (made ?d) (have ?i) (or (sweet ?i) (not (dairy ?i))))
    :effect (and (sweetened ?d) (increase (total-cost) 1))))

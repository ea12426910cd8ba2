; Numeric fluents beyond action costs: ENHSP plans this, Fast Downward does not support it.
(define (domain watering)
  (:requirements :strips :typing :numeric-fluents)
  (:types plant)
  (:predicates (watered ?p - plant))
  (:functions (water) - number (need ?p - plant) - number)
  (:action refill
    :parameters ()
    :precondition (< (water) 3)
    :effect (increase (water) 2))
  (:action pour
    :parameters (?p - plant)
    :precondition (and (not (watered ?p)) (>= (water) (need ?p)))
    :effect (and (watered ?p) (decrease (water) (need ?p)))))

(define (domain broken)
  (:requirements :strips)
  (:predicates (on ?x ?y))
  (:action stack
    :parameters (?x ?y)
    :precondition (on ?x ?y)
    :effect (and (not (on ?x ?y)))

; Legal PDDL that unified-planning rejects by default: the action "open" and the
; predicate "open" share a name (so do "lock" and its predicate).
(define (domain doors)
  (:requirements :strips :typing)
  (:types door key)
  (:predicates (open ?d - door) (closed ?d - door) (lock ?d - door) (fits ?k - key ?d - door) (have ?k - key))
  (:action open
    :parameters (?d - door)
    :precondition (and (closed ?d) (not (lock ?d)))
    :effect (and (open ?d) (not (closed ?d))))
  (:action unlock
    :parameters (?d - door ?k - key)
    :precondition (and (lock ?d) (have ?k) (fits ?k ?d))
    :effect (not (lock ?d)))
  (:action lock
    :parameters (?d - door ?k - key)
    :precondition (and (closed ?d) (have ?k) (fits ?k ?d))
    :effect (lock ?d)))

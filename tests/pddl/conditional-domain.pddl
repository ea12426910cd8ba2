; A conditional effect: pressing the switch lights the lamp only when it is plugged in.
(define (domain conditional)
  (:requirements :strips :conditional-effects)
  (:predicates (plugged) (lit) (pressed))
  (:action press
    :parameters ()
    :precondition (not (pressed))
    :effect (and (pressed) (when (plugged) (lit)))))

(define (problem oops)
  (:domain kitchen)
  (:objects kitchen - room apple - item)
  (:init (agent-at kitchen) (hand-free) (at apple kitchen)
  (:goal (and (holding apple) (at apple

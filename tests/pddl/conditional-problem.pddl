(define (problem conditional-1) (:domain conditional)
  (:init (plugged))
  (:goal (lit)))

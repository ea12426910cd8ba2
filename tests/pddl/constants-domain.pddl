; Domain constants used inside actions and goals; no :typing, no costs (unit cost).
(define (domain laundry)
  (:requirements :strips :equality)
  (:constants washer dryer basket)
  (:predicates (in ?c ?place) (wet ?c) (dry ?c) (cloth ?c))
  (:action load
    :parameters (?c)
    :precondition (and (cloth ?c) (in ?c basket))
    :effect (and (in ?c washer) (not (in ?c basket))))
  (:action wash
    :parameters (?c)
    :precondition (in ?c washer)
    :effect (and (wet ?c) (not (dry ?c))))
  (:action move
    :parameters (?c ?from ?to)
    :precondition (and (cloth ?c) (in ?c ?from) (not (= ?from ?to)))
    :effect (and (in ?c ?to) (not (in ?c ?from))))
  (:action tumble
    :parameters (?c)
    :precondition (and (in ?c dryer) (wet ?c))
    :effect (and (dry ?c) (not (wet ?c)))))

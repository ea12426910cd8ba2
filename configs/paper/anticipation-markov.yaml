# The Markov row of the paper's anticipation comparison alone: 500 experiments of
# configs/paper/anticipation.yaml with the first-order Markov baseline (100 sampled days).
# Runs in well under a minute on two cores.
#
#   aa run configs/paper/anticipation-markov.yaml

domain: household
scene: default
history: {days: 2, seed: 1}
anticipator: {plugin: markov, routines: 100, fallback: null}
planner: {plugin: fast-downward}
executor: {plugin: simulator}
seed: 1
output: ../../runs/paper/anticipation-markov

experiment:
  kind: anticipation
  repetitions: 100
  options: {activities: 3, per_trial: 5}
  sweep:
    anticipator:
      - {plugin: markov, routines: 100, fallback: null}

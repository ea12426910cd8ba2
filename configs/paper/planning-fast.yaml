# A shorter profile of configs/paper/planning.yaml for a small machine: horizons 0, 3 and
# 6 of the paper's Table III, the three Fast Downward configurations, 10 paired
# repetitions, and a time limit of 1 s x (k + 1) per planner call instead of 30 s x (k + 1).
# The anytime configurations stop earlier, so plans are somewhat worse than with the
# paper's limits; the comparison between horizons stays paired.
#
#   aa run configs/paper/planning-fast.yaml -j 2

domain: household
scene: default
routine: {generator: paper, activities: 2, seed: 1}   # ~11 tasks a day (the paper: ~20)
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 0, fallback: null}
planner:
  plugin: fast-downward
  config: seq-sat-lama-2011
  time_limit: 1
  time_limit_per_task: true
executor: {plugin: simulator}
episode: {strategy: chunk, guard: false}   # the paper's method: the joint plan always runs
seed: 1
output: ../../runs/paper/planning-fast

experiment:
  kind: episodes
  repetitions: 10
  workers: 2
  sweep:
    planner.config: [seq-sat-fd-autotune-1, seq-sat-lama-2011, seq-sat-fd-autotune-2]
    anticipator.horizon: [0, 3, 6]

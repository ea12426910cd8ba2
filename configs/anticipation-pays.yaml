# Does anticipation pay? Perfect anticipations (the oracle) against the myopic agent, over
# five seeded three-activity days, with 3 and 6 anticipated tasks; docs/episodes.md has the
# figures this gives.
#
#   aa run configs/anticipation-pays.yaml -j 2        (about 10 minutes on 2 cores)

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 3}
planner: {plugin: fast-downward, config: lama-cost-first, time_limit: 30}
executor: {plugin: simulator}
episode: {strategy: chunk}
compare: [myopic]
seed: 1
output: ../runs/anticipation-pays

experiment:
  kind: episodes
  repetitions: 1
  sweep:
    anticipator.horizon: [3, 6]
    routine.seed: [1, 2, 3, 4, 5]

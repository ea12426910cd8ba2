# The fast planning profile's days and horizons (configs/paper/planning-fast.yaml), planned
# with this framework's method instead of the paper's: the fast-downward plugin's default
# strategy (wastar-restarts) and the guarded joint plan (a joint plan runs only when it is
# cheaper than the same tasks one by one; docs/episodes.md). The ratios are against the
# myopic agent planning with the same strategy (horizon 0). docs/reproduction.md puts the two
# side by side.
#
#   aa run configs/paper/planning-fast-ours.yaml -j 2

domain: household
scene: default
routine: {generator: paper, activities: 2, seed: 1}   # ~11 tasks a day, as planning-fast.yaml
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 0, fallback: null}
planner: {plugin: fast-downward, config: wastar-restarts, time_limit: 30}
executor: {plugin: simulator}
episode: {strategy: chunk, guard: true}
seed: 1
output: ../../runs/paper/planning-fast-ours

experiment:
  kind: episodes
  repetitions: 10
  workers: 2
  sweep:
    anticipator.horizon: [0, 3, 6]

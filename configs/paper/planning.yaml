# The paper's Table III and Fig. 5 (H3): joint planning for the current task and the k
# anticipated ones, k = 0 (myopic) .. 6, with the three Fast Downward configurations.
# 10 paired repetitions: for a repetition, every cell plays the same routine from the same
# scene. Time limit 30 s x (k + 1) per planner call, as in the paper.
#
# The paper's anticipations came from GPT-4 with worked examples, which were near-perfect
# (miss 0.0006, POC 1.0): the oracle stands in for them here, so the cells differ in
# planning only. Use `--set anticipator.plugin=llm` (and a model) for the LLM's.
#
#   aa run configs/paper/planning.yaml -j 2          about 210 episodes; hours on two cores
#   aa run configs/paper/planning-fast.yaml -j 2     the shorter profile

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 0, fallback: null}
planner:
  plugin: fast-downward
  config: seq-sat-lama-2011
  time_limit: 30
  time_limit_per_task: true          # 30 s x (tasks planned jointly)
executor: {plugin: simulator}
episode: {strategy: chunk, guard: false}   # the paper's method: the joint plan always runs
seed: 1
output: ../../runs/paper/planning

experiment:
  kind: episodes
  repetitions: 10
  workers: 2
  sweep:
    planner.config: [seq-sat-fd-autotune-1, seq-sat-lama-2011, seq-sat-fd-autotune-2]
    anticipator.horizon: [0, 1, 2, 3, 4, 5, 6]

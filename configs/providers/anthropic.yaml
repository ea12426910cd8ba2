# The pipeline of configs/default.yaml with the anticipator on Anthropic.
# Only the model string, the server and the key variable differ from the default.
#
#   export ANTHROPIC_API_KEY=sk-ant-...
#   aa run configs/providers/anthropic.yaml
#
# The key is read from the environment only; it appears in no record, cache or log.

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}

anticipator:
  plugin: llm
  horizon: 3
  model: anthropic/claude-3-5-sonnet-20240620
  api_key_env: ANTHROPIC_API_KEY
  examples: true
  constrain: order        # as the default; `--set anticipator.constrain=none` for the paper's plain prompt
  fallback: markov        # used, and recorded, when the model's answer is unusable

planner:
  plugin: fast-downward
  config: wastar-restarts
  time_limit: 30

executor: {plugin: simulator}
episode: {strategy: chunk}
compare: [myopic]
seed: 1
output: ../../runs/anthropic

# The pipeline of configs/default.yaml with the anticipator on a local Ollama server.
# Only the model string, the server and the key variable differ from the default.
#
#   ollama pull llama3.1 && ollama serve    (no key)
#   aa run configs/providers/ollama.yaml
#
# The key is read from the environment only; it appears in no record, cache or log.

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}

anticipator:
  plugin: llm
  horizon: 3
  model: ollama/llama3.1
  api_base: http://localhost:11434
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
output: ../../runs/ollama

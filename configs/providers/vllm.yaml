# The pipeline of configs/default.yaml with the anticipator on a vLLM OpenAI-compatible server.
# Only the model string, the server, the key variable and the mode (scored: vLLM echoes the
# prompt's log-probabilities) differ from the default.
#
#   vllm serve meta-llama/Llama-3.1-8B-Instruct --port 8000; export VLLM_API_KEY=...  (or any value if the server has none)
#   aa run configs/providers/vllm.yaml
#
# The key is read from the environment only; it appears in no record, cache or log.

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}

anticipator:
  plugin: llm
  horizon: 3
  model: hosted_vllm/meta-llama/Llama-3.1-8B-Instruct
  api_base: http://localhost:8000/v1
  api_key_env: VLLM_API_KEY
  mode: score             # vLLM's completions endpoint returns the prompt's log-probabilities (echo)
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
output: ../../runs/vllm

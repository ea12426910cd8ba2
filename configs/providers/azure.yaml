# The pipeline of configs/default.yaml with the anticipator on an Azure OpenAI deployment.
# Only the model string, the server and the key variable differ from the default.
#
#   export AZURE_API_KEY=...   (and edit api_base, the deployment name and api_version)
#   aa run configs/providers/azure.yaml
#
# The key is read from the environment only; it appears in no record, cache or log.

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}

anticipator:
  plugin: llm
  horizon: 3
  model: azure/YOUR-DEPLOYMENT
  api_base: https://YOUR-RESOURCE.openai.azure.com
  api_version: "2024-08-01-preview"
  api_key_env: AZURE_API_KEY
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
output: ../../runs/azure

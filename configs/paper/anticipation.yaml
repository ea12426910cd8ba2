# The paper's Table I and its Markov comparison (H1, H2).
#
# 500 experiments (100 paired repetitions x 5 per trial): each picks three activities at
# random, gives the first task of each as today's tasks and asks for the remaining ones,
# with two routines of earlier days in the prompt. Every cell sees the same activities,
# histories and prompts. Measures (aa_framework.metrics.anticipation_scores): miss ratio,
# POC, KRCC, incorrect, repeats, success.
#
#   aa run configs/paper/anticipation.yaml                       offline: local/gemma3 (Gemma 3 270M, the default local model)
#   aa run configs/paper/anticipation.yaml -o runs/paper/anticipation-gpt-4o \
#     --set experiment.sweep.anticipator='[{plugin: llm, model: gpt-4o, examples: false}, {plugin: llm, model: gpt-4o, examples: true}, {plugin: markov}]'
#
# The model of a cell is its `model` (a litellm model string; see configs/providers/).
# configs/paper/anticipation-markov.yaml is the Markov row alone (under a minute).

domain: household
scene: default
history: {days: 2, seed: 1}          # the two earlier days in the prompt
anticipator: {plugin: markov}        # replaced per cell by the sweep below
planner: {plugin: fast-downward}     # not used by this experiment
executor: {plugin: simulator}        # not used by this experiment
seed: 1
output: ../../runs/paper/anticipation

experiment:
  kind: anticipation
  repetitions: 100
  options: {activities: 3, per_trial: 5}   # 5 prompts per trial go out together (anticipate_many)
  workers: 2                               # two processes, each with its own local model (one per core); more for remote APIs
  sweep:
    anticipator:
      - {plugin: llm, model: local/gemma3, examples: false}   # the paper's "without context" (scored: mode auto)
      - {plugin: llm, model: local/gemma3, examples: true}    # the paper's "with context" (three example days)
      - {plugin: markov, routines: 100}                        # first-order chain over 100 sampled days

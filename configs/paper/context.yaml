# The paper's Table II (H2): anticipation under a constraint that deviates from the week.
#
# The earlier days in the prompt are a weekly schedule, one routine per weekday (Day 1 is
# Monday ... Day 7 is Sunday). Today is Monday with "I have an urgent meeting in the
# morning."; one task of the day has been seen. An experiment succeeds when the anticipated
# tasks keep all of Monday's remaining tasks and add the extra tasks the constraint calls
# for (set up the laptop, prepare clean clothes: the task library's `context` tasks).
# 20 experiments, as in the paper (GPT-3.5-turbo 0.65, GPT-4 0.8).
#
#   aa run configs/paper/context.yaml
#   aa run configs/paper/context.yaml -o runs/paper/context-gpt-4o --set experiment.sweep.anticipator='[{plugin: llm, model: gpt-4o, examples: true}]'

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}   # each weekday's routine: three activities
anticipator: {plugin: llm, model: local/smollm2, examples: true}
planner: {plugin: fast-downward}     # not used by this experiment
executor: {plugin: simulator}        # not used by this experiment
seed: 1
output: ../../runs/paper/context

experiment:
  kind: context
  repetitions: 20
  options:
    day: Monday
    context: Today is a Monday. I have an urgent meeting in the morning.
    extra: [set_up_laptop, prepare_clean_clothes]
    observed: 1
    keep: 1.0
  sweep:
    anticipator:
      - {plugin: llm, model: local/smollm2, examples: true}
      - {plugin: markov, routines: 100}    # knows no context: the floor

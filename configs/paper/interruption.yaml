# The paper's H4 scenario (its Fig. 6): the agent is preparing breakfast, anticipating,
# when the person interrupts: "There is an urgent meeting now. Do not prepare breakfast".
# The agent stops after a step, takes the revised tasks (here the paper's LLM answer:
# put the vegetables back, set up the laptop, prepare clean clothes, then the dishes),
# replans from the state it is in and goes on. The record's `interruptions` part shows
# the tasks before and after, what was dropped, and the plans before and after.
#
#   aa run configs/paper/interruption.yaml
#   aa run configs/paper/interruption.yaml --set 'interruptions.0.tasks=null' -o runs/paper/interruption-asked    ask the anticipator instead
#   aa run configs/paper/interruption.yaml --interactive                         type your own interruption

domain: household
scene: default
routine: [get_vegetable, clean_vegetable, cut_vegetable, cook_vegetable, serve_food,
          collect_dirty_dishes, load_dishwasher, run_dishwasher, put_away_dishes]
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 3, fallback: markov}
planner: {plugin: fast-downward, config: wastar-restarts, time_limit: 30}
executor: {plugin: simulator}
episode: {strategy: chunk}
context: Today is a Monday.
interruptions:
  - after_step: 6
    prompt: There is an urgent meeting now. Do not prepare breakfast.
    tasks: [put_vegetables_back, set_up_laptop, prepare_clean_clothes,
            collect_dirty_dishes, load_dishwasher, run_dishwasher, put_away_dishes]
seed: 1
output: ../../runs/paper/interruption

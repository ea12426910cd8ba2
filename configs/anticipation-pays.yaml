# Does anticipation pay? Perfect anticipations (the oracle) against the myopic agent, over
# ten seeded three-activity days, with 3 and 6 anticipated tasks; before and after, side by
# side: the earlier planner (lama-cost-first, one cost-aware first plan) and the default one
# (wastar-restarts), each with and without the guarded joint plan. The cell
# {planner.config: wastar-restarts, episode.guard: true} is what the default config ships;
# docs/episodes.md has the figures this gives.
#
#   aa run configs/anticipation-pays.yaml -j 2                    (about an hour on 2 cores)
#   aa run configs/anticipation-pays.yaml -j 2 --set experiment.sweep.planner.config=[wastar-restarts] \
#       --set experiment.sweep.episode.guard=[true] -o runs/anticipation-pays-default   (the shipped cell)
#   (the same with --set "experiment.sweep.episode.strategy=[chunk,receding]" -o runs/receding: the receding
#   agent beside the chunk one, docs/episodes.md;
#   the same with --set "experiment.sweep.episode.rolling=[0,3]" -o runs/rolling: the guard without and with
#   its rolling candidate, docs/episodes.md;
#   the same with --set anticipator=markov -o runs/anticipation-pays-markov: a real anticipator;
#   with --set experiment.sweep.routine.seed=[11,13,18,20,21]: the days it was not tuned on)
#   .venv/bin/python benchmarks/ceiling.py runs/anticipation-pays   the whole day as one plan, beside

domain: household
scene: default
routine: {generator: paper, activities: 3, seed: 1}
history: {days: 2, seed: 1}
anticipator: {plugin: oracle, horizon: 3}
planner: {plugin: fast-downward, config: wastar-restarts, time_limit: 30}
executor: {plugin: simulator}
episode: {strategy: chunk, guard: true}
compare: [myopic]
seed: 1
output: ../runs/anticipation-pays

experiment:
  kind: episodes
  repetitions: 1
  sweep:
    planner.config: [lama-cost-first, wastar-restarts]
    episode.guard: [false, true]
    anticipator.horizon: [3, 6]
    routine.seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]

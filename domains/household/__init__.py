"""The household domain's data files (PDDL, tasks, scenes); see docs/household.md."""

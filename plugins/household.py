"""The household domain: the paper's five-room home, 31 tasks in six activities.

Its data (``domain.pddl``, ``tasks.yaml``, ``scenes/*.yaml``) is package data of
``aa_domains.household``, found through :mod:`importlib.resources`, so the domain
works from an installed wheel as well as from the checkout. See docs/household.md.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from aa_framework import FolderDomain, hookimpl


def data_folder() -> Path:
    """The folder that holds the household domain's files."""
    return Path(str(resources.files("aa_domains.household")))


class Household(FolderDomain):
    """The household domain (a :class:`FolderDomain` over the packaged data)."""

    def __init__(self) -> None:
        super().__init__(data_folder(), name="household")


@hookimpl
def register_domains(register):
    register("household", Household)

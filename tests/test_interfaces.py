"""The typing.Protocol interfaces of aa_framework.interfaces, checked against every
built-in plugin (and a class that does not fit)."""

from __future__ import annotations

import pytest

from aa_framework import Anticipation
from aa_framework.interfaces import PROTOCOLS, Anticipator, BatchAnticipator, Planner, Versioned, conforms
from aa_framework.registry import registry

BUILT_IN = [(r.kind, r.name) for r in registry().all() if r.kind in PROTOCOLS and r.distribution == "aa-framework"]


def test_every_kind_has_built_ins():
    assert {kind for kind, _ in BUILT_IN} == set(PROTOCOLS)


@pytest.mark.parametrize("kind,name", BUILT_IN)
def test_built_in_plugins_implement_their_protocol(kind, name):
    cls = registry().get(kind, name).cls
    assert conforms(cls, PROTOCOLS[kind]) == []


def test_instances_satisfy_the_runtime_checkable_protocols():
    reg = registry()
    assert isinstance(reg.build("anticipator", "oracle"), Anticipator)
    llm = reg.build("anticipator", "llm", {"model": "openai/gpt-4o-mini"})
    assert isinstance(llm, BatchAnticipator) and isinstance(llm, Versioned)
    fd = reg.build("planner", "fast-downward")
    assert isinstance(fd, Planner) and isinstance(fd, Versioned)
    assert set(fd.versions()["engines"]) == {"unified-planning", "up-fast-downward"}
    assert llm.versions()["models"] == [{"model": "openai/gpt-4o-mini"}]


def test_a_class_that_does_not_fit_is_told_why():
    class NoMethod:
        pass

    class TooFew:
        def anticipate(self) -> Anticipation: ...

    class WrongReturn:
        def anticipate(self, request) -> list: ...

    class TooMany:
        def solve(self, problem, time_limit, engine) -> None: ...

    assert conforms(NoMethod, Anticipator) == ["NoMethod has no method anticipate()"]
    assert conforms(TooFew, Anticipator) == ["TooFew.anticipate() takes 0 argument(s), the protocol passes 1"]
    assert "annotated to return <class 'list'>" in conforms(WrongReturn, Anticipator)[0]
    assert conforms(TooMany, Planner)[0] == "TooMany.solve() requires 3 argument(s), the protocol passes 2"
    assert conforms(registry().get("anticipator", "oracle").cls, BatchAnticipator) == [
        "Oracle has no method anticipate_many()"]

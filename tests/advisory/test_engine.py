"""The rule engine against hand-computed certainty factors.

Combination: Shortliffe & Buchanan (1975), "A model of inexact reasoning in medicine", Math.
Biosci. 23: 351–379 — same-sign evidence x + y(1 − x) (and its mirror for disbelief); mixed
signs by the EMYCIN rule (x + y)/(1 − min(|x|, |y|)) (Buchanan & Shortliffe, Rule-Based Expert
Systems, 1984, ch. 10). Premises: min over AND, max over OR; a rule fires above CF 0.2 and
contributes rule CF × premise CF (MYCIN). Every expected number below is worked by hand.
"""

import itertools

import pytest

from drilltwin.advisory import Advisory
from drilltwin.advisory.engine import (AllOf, AnyOf, Atom, Fact, Not, advise, combine, combine_all, infer, parse_rules,
                                       premise_cf)

KB_TEXT = """
threshold: 0.2
report: 0.5
advisories:
  kick:
    title: Kick
    action: Shut in.
hypotheses:
  influx: Fluid entering.
rules:
  - id: R1
    if: {all: [flow_high, pit_gain]}
    then: influx
    cf: 0.8
    why: Returns up and pits gaining.
  - id: R2
    if: pit_gain
    then: influx
    cf: 0.5
  - id: R3
    if: influx
    then: kick
    cf: 0.9
  - id: R4
    if: {any: [pumps_off, connection]}
    then: kick
    cf: -0.6
    why: Flow-back on a connection.
"""
FACT_NAMES = {"flow_high", "pit_gain", "pumps_off", "connection"}


@pytest.fixture
def kb():
    return parse_rules(KB_TEXT, FACT_NAMES)


@pytest.mark.parametrize("x, y, expected", [
    (0.6, 0.4, 0.76),                    # 0.6 + 0.4 × 0.4
    (-0.5, -0.4, -0.7),                  # −(0.5 + 0.4 × 0.5)
    (0.8, -0.3, 0.5 / 0.7),              # (0.8 − 0.3)/(1 − 0.3)
    (0.3, -0.8, -0.5 / 0.7),
    (0.5, 0.0, 0.5),
    (1.0, -0.5, 1.0),                    # (1 − 0.5)/(1 − 0.5)
])
def test_combination_by_hand(x, y, expected):
    assert combine(x, y) == pytest.approx(expected, rel=1e-12)
    assert combine(y, x) == pytest.approx(expected, rel=1e-12)


def test_mixed_evidence_is_order_free():
    """MB = 0.9 ⊕ 0.5 = 0.95, MD = 0.4, CF = (0.95 − 0.4)/(1 − 0.4) = 0.91667, in any order."""
    for order in itertools.permutations([0.9, 0.5, -0.4]):
        assert combine_all(order) == pytest.approx(0.55 / 0.6, rel=1e-12)


def test_certain_conflict_and_bad_cf_refused():
    with pytest.raises(ValueError, match="undefined"):
        combine(1.0, -1.0)
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        combine(1.2, 0.1)


def test_premise_min_max_not():
    cf = {"a": 0.7, "b": 0.4}
    assert premise_cf(AllOf((Atom("a"), Atom("b"))), cf) == 0.4
    assert premise_cf(AnyOf((Atom("a"), Atom("b"))), cf) == 0.7
    assert premise_cf(Not(Atom("a")), cf) == -0.7
    assert premise_cf(AllOf((Atom("a"), Not(Atom("c")))), cf) == 0.0  # unknown counts 0


def test_forward_chaining_by_hand(kb):
    """flow_high 0.7, pit_gain 0.6: R1 0.8 × min(0.7, 0.6) = 0.48, R2 0.5 × 0.6 = 0.30,
    influx = 0.48 + 0.30 × 0.52 = 0.636; R3: kick = 0.9 × 0.636 = 0.5724."""
    res = infer(kb, [Fact("flow_high", 0.7), Fact("pit_gain", 0.6)])
    assert res.cf["influx"] == pytest.approx(0.636, rel=1e-12)
    assert res.cf["kick"] == pytest.approx(0.5724, rel=1e-12)


def test_negative_rule_and_threshold(kb):
    """With pumps_off 0.5, R4 adds −0.6 × 0.5 = −0.3: kick = (0.5724 − 0.3)/(1 − 0.3) = 0.38914,
    below the 0.5 report threshold. A premise at exactly 0.2 does not fire."""
    facts = [Fact("flow_high", 0.7), Fact("pit_gain", 0.6), Fact("pumps_off", 0.5)]
    assert infer(kb, facts).cf["kick"] == pytest.approx(0.2724 / 0.7, rel=1e-12)
    assert advise(kb, facts) == []
    assert infer(kb, [Fact("pit_gain", 0.2)]).cf["influx"] == 0.0
    assert infer(kb, [Fact("pit_gain", 0.21)]).cf["influx"] == pytest.approx(0.105)


def test_advisory_carries_certainty_chain_and_action(kb):
    (a,) = advise(kb, [Fact("flow_high", 0.7, detail="(returns +8 %)"), Fact("pit_gain", 0.6)])
    assert a.type == "kick" and a.action == "Shut in." and a.certainty == pytest.approx(0.5724)
    (r3,) = a.why
    assert r3.rule.id == "R3" and r3.contribution == pytest.approx(0.5724)
    (influx,) = r3.evidence
    assert influx.name == "influx" and [f.rule.id for f in influx.firings] == ["R1", "R2"]
    assert {e.name: e.cf for e in influx.firings[0].evidence} == {"flow_high": 0.7, "pit_gain": 0.6}
    text = a.explain()
    for needle in ("R1", "R2", "R3", "flow_high", "returns +8 %", "Returns up and pits gaining."):
        assert needle in text
    assert a.to_dict()["why"][0]["evidence"][0]["because"][0]["rule"] == "R1"


def test_a_conclusion_becomes_the_twins_advisory(kb):
    (a,) = advise(kb, [Fact("flow_high", 0.7, detail="(returns +8 %)"), Fact("pit_gain", 0.6)])
    advisory = a.advisory(1.7e9, "alarm")
    assert isinstance(advisory, Advisory)
    assert (advisory.time_s, advisory.severity, advisory.code, advisory.message) == (1.7e9, "alarm", "ADVISOR_KICK",
                                                                                      "Kick: Shut in.")
    assert advisory.certainty == a.certainty and advisory.why == tuple(a.explain().splitlines()[1:])
    assert advisory.why[0].strip().startswith("R3")


def test_unknown_fact_in_input_refused(kb):
    with pytest.raises(ValueError, match="pit_gian"):
        infer(kb, [Fact("pit_gian", 0.5)])
    with pytest.raises(ValueError, match="cf"):
        Fact("pit_gain", 1.5)

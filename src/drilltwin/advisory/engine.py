"""Forward-chaining rule engine with certainty factors (MYCIN / EMYCIN).

Facts and conclusions carry a certainty factor CF in [−1, 1] (1 certain, −1 certainly not,
0 unknown). A rule "if P then H with cf" fires when CF(P) > threshold (0.2 in MYCIN) and
contributes cf × CF(P) to H. CF(P) is the minimum over AND, the maximum over OR, and the
negation over NOT. Contributions to one conclusion combine as in Shortliffe & Buchanan
(1975), "A model of inexact reasoning in medicine", Math. Biosci. 23: 351–379: positive ones
into a measure of belief MB = x + y(1 − x), negative ones likewise into a measure of disbelief
MD, and then, by the EMYCIN mixed-sign rule (Buchanan & Shortliffe, Rule-Based Expert Systems,
1984, ch. 10), CF = (MB − MD) / (1 − min(MB, MD)). Accumulating each sign first makes the
result independent of the order the rules fire in. Conclusions are evaluated in dependency
order (the rule graph must be acyclic), so a hypothesis is final before any rule reads it.

The knowledge base is data (YAML, see `load_rules`); every refusal names the file's line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Union

import yaml

from ..io.advisory import Advisory

# ---------------------------------------------------------------- certainty arithmetic


def combine(x: float, y: float) -> float:
    """Combine two CFs for one hypothesis (MYCIN same-sign rules, EMYCIN mixed-sign rule)."""
    return combine_all((x, y))


def combine_all(cfs: Iterable[float]) -> float:
    """Combine any number of CFs: MB over the positive ones, MD over the negative ones,
    CF = (MB − MD)/(1 − min(MB, MD)). ValueError for a CF outside [−1, 1] or for certain
    belief and certain disbelief together (undefined)."""
    mb = md = 0.0
    for cf in cfs:
        if not (isinstance(cf, (int, float)) and math.isfinite(cf) and -1.0 <= cf <= 1.0):
            raise ValueError(f"certainty factor = {cf!r}: must be a number in [-1, 1]")
        if cf > 0:
            mb = mb + cf * (1.0 - mb)
        elif cf < 0:
            md = md - cf * (1.0 - md)
    if mb == 1.0 and md == 1.0:
        raise ValueError("certainty factors: certain belief (+1) and certain disbelief (-1) together are undefined")
    return (mb - md) / (1.0 - min(mb, md))


# ---------------------------------------------------------------- premises


@dataclass(frozen=True)
class Atom:
    """A fact or hypothesis named in a premise, with its line in the rule file."""

    name: str
    line: int = 0


@dataclass(frozen=True)
class AllOf:
    parts: tuple["Premise", ...]


@dataclass(frozen=True)
class AnyOf:
    parts: tuple["Premise", ...]


@dataclass(frozen=True)
class Not:
    part: "Premise"


Premise = Union[Atom, AllOf, AnyOf, Not]


def premise_cf(premise: Premise, cf: Mapping[str, float]) -> float:
    """CF of a premise: min over AND, max over OR, −CF for NOT; unknown names count 0."""
    if isinstance(premise, Atom):
        return cf.get(premise.name, 0.0)
    if isinstance(premise, AllOf):
        return min(premise_cf(p, cf) for p in premise.parts)
    if isinstance(premise, AnyOf):
        return max(premise_cf(p, cf) for p in premise.parts)
    return -premise_cf(premise.part, cf)


def atoms(premise: Premise) -> tuple[Atom, ...]:
    """Every name a premise reads, in order."""
    if isinstance(premise, Atom):
        return (premise,)
    if isinstance(premise, Not):
        return atoms(premise.part)
    return tuple(a for p in premise.parts for a in atoms(p))


def premise_text(premise: Premise) -> str:
    if isinstance(premise, Atom):
        return premise.name
    if isinstance(premise, Not):
        return f"not {premise_text(premise.part)}"
    word = " and " if isinstance(premise, AllOf) else " or "
    return "(" + word.join(premise_text(p) for p in premise.parts) + ")"


# ---------------------------------------------------------------- knowledge base


@dataclass(frozen=True)
class Rule:
    """If premise then conclusion with certainty cf [−1, 1]; why: the rule's reason."""

    id: str
    premise: Premise
    conclusion: str
    cf: float
    why: str = ""
    line: int = 0


@dataclass(frozen=True)
class AdvisoryType:
    """A conclusion reported to the driller: its title and the recommended action."""

    name: str
    title: str
    action: str


@dataclass(frozen=True)
class KnowledgeBase:
    """Rules, the advisory types and intermediate hypotheses they conclude, the facts they may
    read, the firing threshold on a premise CF and the CF an advisory needs to be reported."""

    rules: tuple[Rule, ...]
    advisories: Mapping[str, AdvisoryType]
    hypotheses: Mapping[str, str]
    facts: frozenset[str]
    threshold: float = 0.2
    report: float = 0.5
    order: tuple[str, ...] = field(default=())

    def rules_for(self, conclusion: str) -> tuple[Rule, ...]:
        return tuple(r for r in self.rules if r.conclusion == conclusion)


@dataclass(frozen=True)
class Fact:
    """An observation: name, CF [−1, 1], the measured value behind it and a short text."""

    name: str
    cf: float
    value: float | None = None
    detail: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.cf, (int, float)) and math.isfinite(self.cf) and -1.0 <= self.cf <= 1.0):
            raise ValueError(f"fact {self.name}: cf = {self.cf!r}: must be a number in [-1, 1]")


@dataclass(frozen=True)
class Evidence:
    """One name a fired rule read: its CF and, for a hypothesis, the rules that made it."""

    name: str
    cf: float
    detail: str = ""
    firings: tuple["Firing", ...] = ()


@dataclass(frozen=True)
class Firing:
    """A rule that fired: its premise CF, its contribution cf × CF(premise), its evidence."""

    rule: Rule
    premise_cf: float
    contribution: float
    evidence: tuple[Evidence, ...]

    def to_dict(self) -> dict:
        return {"rule": self.rule.id, "if": premise_text(self.rule.premise), "rule_cf": self.rule.cf,
                "premise_cf": round(self.premise_cf, 4), "contribution": round(self.contribution, 4),
                "why": self.rule.why,
                "evidence": [{"name": e.name, "cf": round(e.cf, 4), "detail": e.detail,
                              "because": [f.to_dict() for f in e.firings]} for e in self.evidence]}


@dataclass(frozen=True)
class Conclusion:
    """A reported conclusion: type, title, certainty [−1, 1], recommended action, and why
    (the rules that fired for it, down to the facts). `advisory` makes it the twin's one
    advisory type (drilltwin.io.advisory.Advisory)."""

    type: str
    title: str
    certainty: float
    action: str
    why: tuple[Firing, ...]

    def to_dict(self) -> dict:
        return {"type": self.type, "title": self.title, "certainty": round(self.certainty, 4),
                "action": self.action, "why": [f.to_dict() for f in self.why]}

    def advisory(self, time_s: float, severity: str) -> Advisory:
        """This conclusion as an Advisory at time_s [s UNIX UTC] with `severity`: code
        ADVISOR_<TYPE>, message "title: action", why the explanation's lines below its title."""
        return Advisory(time_s, severity, f"ADVISOR_{self.type.upper()}", f"{self.title}: {self.action}",
                        float(self.certainty), tuple(self.explain().splitlines()[1:]))

    def explain(self) -> str:
        """The chain as indented text: rule, its contribution, the evidence below it."""
        lines = [f"{self.title} (CF {self.certainty:.2f}): {self.action}"]

        def walk(firings: tuple[Firing, ...], depth: int) -> None:
            for f in firings:
                lines.append(f"{'  ' * depth}{f.rule.id}: if {premise_text(f.rule.premise)} "
                             f"(CF {f.premise_cf:.2f}) × {f.rule.cf:+.2f} → {f.contribution:+.2f}  {f.rule.why}")
                for e in f.evidence:
                    lines.append(f"{'  ' * (depth + 1)}{e.name} = {e.cf:+.2f} {e.detail}".rstrip())
                    walk(e.firings, depth + 2)

        walk(self.why, 1)
        return "\n".join(lines)


@dataclass(frozen=True)
class Inference:
    """All conclusions' CFs and the firings behind each."""

    cf: Mapping[str, float]
    firings: Mapping[str, tuple[Firing, ...]]


def infer(kb: KnowledgeBase, facts: Mapping[str, Fact] | Iterable[Fact]) -> Inference:
    """Forward chaining over the knowledge base in dependency order."""
    given = {f.name: f for f in (facts.values() if isinstance(facts, Mapping) else facts)}
    unknown = sorted(set(given) - kb.facts)
    if unknown:
        raise ValueError(f"facts: unknown name(s) {', '.join(unknown)}; the knowledge base reads "
                         f"{', '.join(sorted(kb.facts))}")
    cf = {name: f.cf for name, f in given.items()}
    firings: dict[str, tuple[Firing, ...]] = {}
    for conclusion in kb.order:
        fired = []
        for rule in kb.rules_for(conclusion):
            p = premise_cf(rule.premise, cf)
            if p > kb.threshold:
                seen = dict.fromkeys(a.name for a in atoms(rule.premise))
                evidence = tuple(Evidence(n, cf.get(n, 0.0), given[n].detail if n in given else "",
                                          firings.get(n, ())) for n in seen)
                fired.append(Firing(rule, p, rule.cf * p, evidence))
        firings[conclusion] = tuple(fired)
        cf[conclusion] = combine_all(f.contribution for f in fired)
    return Inference(cf, firings)


def advise(kb: KnowledgeBase, facts: Mapping[str, Fact] | Iterable[Fact]) -> list[Conclusion]:
    """The advisory types with CF ≥ the report threshold, most certain first."""
    result = infer(kb, facts)
    out = [Conclusion(name, a.title, result.cf[name], a.action, result.firings[name])
           for name, a in kb.advisories.items() if result.cf[name] >= kb.report]
    return sorted(out, key=lambda a: -a.certainty)


# ---------------------------------------------------------------- the rule file


class RuleFileError(ValueError):
    """A knowledge-base file that cannot be used: names the file, the line and the reason."""

    def __init__(self, source: str, line: int, reason: str):
        self.source, self.line, self.reason = source, line, reason
        super().__init__(f"{source}:{line}: {reason}")


_TOP = {"threshold", "report", "advisories", "hypotheses", "rules"}
_RULE = {"id", "if", "then", "cf", "why"}


class _Reader:
    """Walks the composed YAML node tree so that every value keeps its line number."""

    def __init__(self, source: str, facts: Iterable[str]):
        self.source = source
        self.facts = frozenset(facts)
        self._scalar = yaml.constructor.SafeConstructor()

    def fail(self, node: yaml.Node | None, reason: str) -> RuleFileError:
        return RuleFileError(self.source, node.start_mark.line + 1 if node is not None else 1, reason)

    def mapping(self, node: yaml.Node, what: str,
                allowed: set[str] | None = None) -> dict[str, tuple[yaml.Node, yaml.Node]]:
        if not isinstance(node, yaml.MappingNode):
            raise self.fail(node, f"{what}: expected a mapping")
        out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        for key, value in node.value:
            name = self.text(key, f"{what}: key")
            if name in out:
                first = out[name][0].start_mark.line + 1
                raise self.fail(key, f"{what}: duplicate key {name!r} (first on line {first})")
            if allowed is not None and name not in allowed:
                raise self.fail(key, f"{what}: unknown key {name!r}; allowed: {', '.join(sorted(allowed))}")
            out[name] = (key, value)
        return out

    def text(self, node: yaml.Node, what: str) -> str:
        if not (isinstance(node, yaml.ScalarNode) and node.tag.endswith(":str") and node.value.strip()):
            raise self.fail(node, f"{what}: expected a non-empty text")
        return node.value.strip()

    def number(self, node: yaml.Node, what: str, low: float, high: float) -> float:
        value = self._scalar.construct_object(node) if isinstance(node, yaml.ScalarNode) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(node, f"{what} = {getattr(node, 'value', node)!r}: expected a number in [{low}, {high}]")
        if not low <= value <= high:
            raise self.fail(node, f"{what} = {value!r}: outside the valid range [{low}, {high}]")
        return float(value)

    def premise(self, node: yaml.Node, known: set[str], rule_id: str) -> Premise:
        if isinstance(node, yaml.ScalarNode):
            name = self.text(node, f"rule {rule_id}: premise")
            if name not in known:
                raise self.fail(node, f"rule {rule_id}: unknown fact {name!r} (not a fact, hypothesis or advisory)")
            return Atom(name, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            items = self.mapping(node, f"rule {rule_id}: premise", {"all", "any", "not"})
            if len(items) != 1:
                raise self.fail(node, f"rule {rule_id}: a premise mapping holds exactly one of all, any, not")
            (op, (_, value)), = items.items()
            if op == "not":
                return Not(self.premise(value, known, rule_id))
            if not (isinstance(value, yaml.SequenceNode) and value.value):
                raise self.fail(value, f"rule {rule_id}: '{op}' needs a non-empty list of premises")
            parts = tuple(self.premise(v, known, rule_id) for v in value.value)
            return AllOf(parts) if op == "all" else AnyOf(parts)
        raise self.fail(node, f"rule {rule_id}: a premise is a name or a mapping with all/any/not")


def parse_rules(text: str, facts: Iterable[str], source: str = "<rules>") -> KnowledgeBase:
    """Parse and validate a knowledge base; `facts` is the vocabulary of observable facts.

    Refused, with the line: YAML syntax errors, duplicate keys, unknown or missing fields,
    a CF outside [−1, 1], a duplicate rule id, an unknown fact, a conclusion that is neither
    an advisory nor a hypothesis, an advisory no rule concludes, a hypothesis no rule reads
    or concludes, and cycles in the rule graph."""
    reader = _Reader(source, facts)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise RuleFileError(source, mark.line + 1 if mark else 1, f"YAML syntax error: {exc.problem}") from None
    if root is None:
        raise RuleFileError(source, 1, "empty file: expected the keys " + ", ".join(sorted(_TOP)))
    top = reader.mapping(root, "file", _TOP)
    for key in ("advisories", "rules"):
        if key not in top:
            raise reader.fail(root, f"file: missing key {key!r}")
    threshold = reader.number(top["threshold"][1], "threshold", 0.0, 1.0) if "threshold" in top else 0.2
    report = reader.number(top["report"][1], "report", 0.0, 1.0) if "report" in top else 0.5

    adv_nodes = reader.mapping(top["advisories"][1], "advisories")
    advisories: dict[str, AdvisoryType] = {}
    for name, (key, node) in adv_nodes.items():
        if name in reader.facts:
            raise reader.fail(key, f"advisory {name!r}: the name is already a fact")
        fields = reader.mapping(node, f"advisory {name}", {"title", "action"})
        for need in ("title", "action"):
            if need not in fields:
                raise reader.fail(node, f"advisory {name}: missing field {need!r}")
        advisories[name] = AdvisoryType(name, reader.text(fields["title"][1], f"advisory {name}: title"),
                                        reader.text(fields["action"][1], f"advisory {name}: action"))
    hyp_nodes = reader.mapping(top["hypotheses"][1], "hypotheses") if "hypotheses" in top else {}
    hypotheses: dict[str, str] = {}
    for name, (key, node) in hyp_nodes.items():
        if name in advisories or name in reader.facts:
            raise reader.fail(key, f"hypothesis {name!r}: the name is already an advisory or a fact")
        hypotheses[name] = reader.text(node, f"hypothesis {name}")
    derived = set(advisories) | set(hypotheses)
    known = set(reader.facts) | derived

    rules_node = top["rules"][1]
    if not (isinstance(rules_node, yaml.SequenceNode) and rules_node.value):
        raise reader.fail(rules_node, "rules: expected a non-empty list of rules")
    rules: list[Rule] = []
    first_line: dict[str, int] = {}
    for node in rules_node.value:
        fields = reader.mapping(node, "rule", _RULE)
        rule_id = reader.text(fields["id"][1], "rule: id") if "id" in fields else None
        label = rule_id or f"on line {node.start_mark.line + 1}"
        for need in ("id", "if", "then", "cf"):
            if need not in fields:
                raise reader.fail(node, f"rule {label}: missing field {need!r}")
        if rule_id in first_line:
            raise reader.fail(fields["id"][1],
                              f"rule {rule_id}: duplicate rule id (first on line {first_line[rule_id]})")
        first_line[rule_id] = node.start_mark.line + 1
        then = reader.text(fields["then"][1], f"rule {rule_id}: then")
        if then not in derived:
            raise reader.fail(fields["then"][1],
                              f"rule {rule_id}: conclusion {then!r} is not a declared advisory or hypothesis")
        why = reader.text(fields["why"][1], f"rule {rule_id}: why") if "why" in fields else ""
        rules.append(Rule(rule_id, reader.premise(fields["if"][1], known, rule_id), then,
                          reader.number(fields["cf"][1], f"rule {rule_id}: cf", -1.0, 1.0), why,
                          node.start_mark.line + 1))

    concluded = {r.conclusion for r in rules}
    read = {a.name for r in rules for a in atoms(r.premise)}
    for name in advisories:
        if name not in concluded:
            raise reader.fail(adv_nodes[name][0], f"advisory {name!r}: no rule concludes it")
    for name, (key, _) in hyp_nodes.items():
        if name not in concluded or name not in read:
            raise reader.fail(key, f"hypothesis {name!r}: must be concluded by a rule and read by another")
    order = _dependency_order(rules, derived, source)
    return KnowledgeBase(tuple(rules), advisories, hypotheses, frozenset(reader.facts), threshold, report, order)


def _dependency_order(rules: list[Rule], derived: set[str], source: str) -> tuple[str, ...]:
    """Conclusions sorted so that each comes after every derived name its rules read."""
    needs = {name: set() for name in derived}
    for r in rules:
        needs[r.conclusion] |= {a.name for a in atoms(r.premise) if a.name in derived}
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str, path: list[str]) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cycle = path[path.index(name):] + [name]
            rule = next(r for r in rules
                        if r.conclusion == cycle[0] and any(a.name == cycle[1] for a in atoms(r.premise)))
            raise RuleFileError(source, rule.line, f"rule {rule.id}: cycle in the rule graph: {' -> '.join(cycle)}")
        state[name] = 1
        for dep in sorted(needs[name]):
            visit(dep, path + [name])
        state[name] = 2
        order.append(name)

    for name in sorted(derived):
        visit(name, [])
    return tuple(order)


def load_rules(path: str | Path, facts: Iterable[str]) -> KnowledgeBase:
    """Read and validate a rule file (see `parse_rules`)."""
    path = Path(path)
    return parse_rules(path.read_text(encoding="utf-8"), facts, str(path))

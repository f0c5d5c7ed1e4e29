"""The expert-system advisor (thesis chapter 2): facts derived from rig tracks, a knowledge base
of if-then rules with certainty factors (YAML, `data/rules.yaml`), and a forward-chaining
engine whose every conclusion carries its certainty, the chain that produced it and an action,
and becomes the twin's one advisory type (Advisory, drilltwin.io.advisory) with `advisory`.

    kb = knowledge_base()
    for c in advise(kb, derive_facts(Window(t_s, tracks))):
        print(c.explain())
        store.add_advisory("A-1", c.advisory(t_s[-1], "warning"))
"""

from __future__ import annotations

from pathlib import Path

from ..io.advisory import Advisory
from .engine import Conclusion, Fact, KnowledgeBase, RuleFileError, advise, infer, load_rules
from .facts import FACTS, Context, Window, derive_facts

RULES_PATH = Path(__file__).with_name("data") / "rules.yaml"


def knowledge_base(path: str | Path = RULES_PATH) -> KnowledgeBase:
    """The knowledge base in `path` (default: the packaged rules), checked against FACTS."""
    return load_rules(path, FACTS)


__all__ = ["Advisory", "Conclusion", "Context", "FACTS", "Fact", "KnowledgeBase", "RULES_PATH", "RuleFileError",
           "Window", "advise", "derive_facts", "infer", "knowledge_base", "load_rules"]

"""Rules over the knowledge base's data: the SHACL integrity shapes of ``rules/shapes.ttl`` (as SPARQL on
Oxigraph, or by pySHACL), the SHACL-AF inference rules of ``rules/inference/`` (run on Oxigraph, or by pySHACL
as the baseline) and the SWRL rule of ``rules/swrl/`` (run by Pellet)."""

from .inference import InferenceReport, run_rules, run_rules_pyshacl
from .loading import Rule, RuleError, load_rules, rule_files, rules_graph
from .shacl import Violation, shapes_path, validate, with_class_closure
from .shacl_oxigraph import ShapeError, compile_shapes, validate_store

__all__ = ["InferenceReport", "Rule", "RuleError", "ShapeError", "Violation", "compile_shapes", "load_rules",
           "rule_files", "rules_graph", "run_rules", "run_rules_pyshacl", "shapes_path", "validate",
           "validate_store", "with_class_closure"]

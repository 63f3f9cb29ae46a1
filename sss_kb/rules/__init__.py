"""Rules over the knowledge base's data: the SHACL integrity shapes of ``rules/shapes.ttl``."""

from .shacl import Violation, shapes_path, validate

__all__ = ["Violation", "shapes_path", "validate"]

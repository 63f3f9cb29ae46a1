"""Qualitative spatial reasoning with RCC8: pure maths on relation masks, no RDF.

- :mod:`.relations`: the eight base relations, their names and converses;
- :mod:`.calculus`: relations as 8-bit sets, converse and composition tables, the subclass H8;
- :mod:`.closure`: algebraic closure (path consistency) with a queue;
- :mod:`.search`: backtracking search for consistency and scenarios;
- :mod:`.conflicts`: minimal conflicting sets of facts (QuickXplain) and why they conflict;
- :mod:`.network`: networks, random A(n, d, l) instances, the CSP text format;
- :mod:`.geometry`: RCC8 from boxes and voxel sets.

The names below are imported on first use, so that importing one module (the
knowledge base's vocabulary reads :mod:`.relations`) does not load numba's kernels.
"""

from importlib import import_module

_EXPORTS = {
    "NAMES": "relations", "CONVERSE_NAMES": "relations",
    "parse_relation": "calculus", "relation_names": "calculus", "format_relation": "calculus",
    "converse": "calculus", "compose": "calculus",
    "algebraic_closure": "closure",
    "solve": "search",
    "Fact": "conflicts", "Conflict": "conflicts", "find_conflicts": "conflicts", "quickxplain": "conflicts",
    "Network": "network", "CSPFormatError": "network", "random_network": "network", "parse_csp": "network",
    "read_csp": "network", "write_csp": "network",
    "box_relations": "geometry", "box_pair_relations": "geometry", "voxelise": "geometry",
    "voxel_relation": "geometry", "voxel_relations": "geometry",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f".{_EXPORTS[name]}", __name__), name)

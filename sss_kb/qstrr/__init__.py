"""Qualitative spatial reasoning with RCC8.

- :mod:`.calculus`: base relations as 8-bit sets, converse and composition tables, the subclass H8;
- :mod:`.closure`: algebraic closure (path consistency) with a queue;
- :mod:`.consistency`: backtracking search for consistency and scenarios;
- :mod:`.network`: networks, random A(n, d, l) instances, the CSP text format;
- :mod:`.geometry`: RCC8 from boxes and voxel sets.
"""

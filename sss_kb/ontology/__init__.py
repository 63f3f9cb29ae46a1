"""The SSS ontology: its Turtle modules, the release file, the checks, and the OWL reasoners.

- :mod:`.modules`: the Turtle modules in ``ontology/`` and their merged graph;
- :mod:`.release`: the single-file release, ``ontology/release/sss.owl``;
- :mod:`.checks`: the static checks;
- :mod:`.report`: `sss ontology check`, the static checks and the reasoners in one report;
- :mod:`.reasoners`: HermiT, Pellet explanations and the OWL 2 DL profile (Java).
"""

from .checks import (
    Finding,
    check_annotations,
    check_module_headers,
    check_simple_properties,
    entity_count,
    non_simple_properties,
    static_findings,
)
from .modules import (
    MODULES,
    TOP_MODULE,
    OntologyError,
    load_modules,
    merged_graph,
    module_iri,
    module_path,
    ontology_dir,
    parse_turtle_file,
)
from .reasoners import ReasonerError, hermit_is_consistent, owl2_dl_violations, pellet_explain
from .release import RELEASE_NAME, build_release, default_release_path
from .report import CheckReport, check_ontology, data_graph_from_files

__all__ = [
    "MODULES", "TOP_MODULE", "RELEASE_NAME", "OntologyError", "ReasonerError", "Finding", "CheckReport",
    "ontology_dir", "module_path", "module_iri", "parse_turtle_file", "load_modules", "merged_graph",
    "build_release", "default_release_path", "check_ontology", "data_graph_from_files", "static_findings",
    "check_simple_properties", "non_simple_properties", "check_annotations", "check_module_headers", "entity_count",
    "hermit_is_consistent", "owl2_dl_violations", "pellet_explain",
]

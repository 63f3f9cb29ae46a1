"""`sss ontology check`: parse, OWL 2 DL profile, simple-property rule, HermiT consistency.

When HermiT finds the ontology (with any data given) inconsistent, Pellet is
asked for a justification so that the report names the individuals and the
axioms that clash, the way Protégé's explanation view does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rdflib import Graph

from . import ontology
from .ontology import Finding, OntologyError
from .owl_tools import hermit_is_consistent, owl2_dl_violations, pellet_explain


@dataclass
class CheckReport:
    """What `sss ontology check` found; ``ok`` is true when nothing is wrong."""

    findings: list[Finding] = field(default_factory=list)
    consistent: bool | None = None
    in_owl2_dl: bool | None = None
    triples: int = 0
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.findings and self.consistent is not False and self.in_owl2_dl is not False

    def named_individuals(self) -> list[str]:
        """IRIs of the individuals that the inconsistency findings name."""
        names: list[str] = []
        for f in self.findings:
            if f.check == "consistency":
                names += [s for s in f.subjects if s not in names]
        return names

    def text(self) -> str:
        lines = [f"ontology: {self.triples} triples, " + ", ".join(f"{v} {k}" for k, v in self.counts.items())]
        lines.append("parse: ok" if not any(f.check == "parse" for f in self.findings) else "parse: FAILED")
        if self.in_owl2_dl is not None:
            lines.append("OWL 2 DL profile: " + ("ok" if self.in_owl2_dl else "VIOLATED"))
        simple = [f for f in self.findings if f.check == "simple-property"]
        lines.append("simple-property rule: " + ("ok" if not simple else f"{len(simple)} violation(s)"))
        if self.consistent is not None:
            lines.append("HermiT consistency: " + ("consistent" if self.consistent else "INCONSISTENT"))
        for f in self.findings:
            lines.append(f"  - {f}")
        lines.append("result: " + ("OK" if self.ok else "FAILED"))
        return "\n".join(lines)


def check_ontology(data: Graph | None = None, *, reasoner: bool = True, profile: bool = True,
                   explain: bool = True) -> CheckReport:
    """Check the SSS ontology, optionally together with instance data.

    Parameters
    ----------
    data : rdflib.Graph, optional
        Individuals and facts to check against the ontology (for example a
        knowledge base's ingest graphs).
    reasoner : bool
        Run HermiT for consistency.
    profile : bool
        Run the OWL API's OWL 2 DL profile check.
    explain : bool
        When inconsistent, ask Pellet which axioms and individuals clash.
    """
    report = CheckReport()
    try:
        modules = ontology.load_modules()
    except OntologyError as exc:
        report.findings.append(Finding("parse", str(exc)))
        return report
    report.findings += ontology.static_findings(modules)
    merged = ontology.merged_graph(modules)
    report.counts = ontology.entity_count(merged)
    if data is not None:
        data_findings = ontology.check_simple_properties(merged + data)
        report.findings += [f for f in data_findings if f not in report.findings]
        merged += data
    report.triples = len(merged)
    if profile:
        violations = owl2_dl_violations(merged)
        report.in_owl2_dl = not violations
        report.findings += [Finding("owl2-dl", v) for v in violations]
    if reasoner:
        report.consistent = hermit_is_consistent(merged)
        if not report.consistent and explain:
            explanations = pellet_explain(merged)
            for e in explanations:
                who = ", ".join(e.individuals) if e.individuals else "no named individual"
                report.findings.append(Finding("consistency", f"inconsistent: {who} -- because {e}", e.individuals))
            if not explanations:
                report.findings.append(Finding("consistency", "inconsistent, and Pellet gave no explanation"))
    return report


def data_graph_from_files(files) -> Graph:
    """The individuals of several RDF files in one graph; a missing or broken file raises LoadError."""
    import rdflib

    from .store import LoadError

    data = Graph()
    for f in files:
        try:
            data.parse(f, format=rdflib.util.guess_format(str(f)) or "turtle")
        except FileNotFoundError:
            raise LoadError(f"{f}: no such file") from None
        except Exception as exc:
            raise LoadError(f"{f}: cannot parse: {exc}") from None
    return data

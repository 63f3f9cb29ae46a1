"""`sss ontology check`: the static checks, then the reasoners, as one report.

The reasoners (:mod:`sss_kb.ontology.reasoners`) add the OWL 2 DL profile and
HermiT's consistency. When HermiT finds the ontology (with any data given)
inconsistent, Pellet is asked for a justification so that the report names the
individuals and the axioms that clash, the way Protégé's explanation view does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rdflib import Graph

from .checks import Finding, check_simple_properties, entity_count, static_findings
from .modules import OntologyError, load_modules, merged_graph
from .reasoners import hermit_is_consistent, owl2_dl_violations, pellet_explain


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

    Returns
    -------
    report : CheckReport

    Examples
    --------
    Without the Java reasoners only the static checks run:

    >>> report = check_ontology(reasoner=False, profile=False)
    >>> report.ok, report.consistent, report.in_owl2_dl
    (True, None, None)

    Data declaring NTPP transitive breaks the simple-property rule, for NTPP and its inverse NTPPi:

    >>> data = Graph().parse(format="turtle", data="@prefix owl: <http://www.w3.org/2002/07/owl#> . "
    ...     "<https://w3id.org/sss/ontology#NTPP> a owl:TransitiveProperty .")
    >>> report = check_ontology(data, reasoner=False, profile=False)
    >>> report.ok, [(f.check, f.subjects[0].split("#")[1]) for f in report.findings]
    (False, [('simple-property', 'NTPP'), ('simple-property', 'NTPPi')])
    """
    report = CheckReport()
    try:
        modules = load_modules()
    except OntologyError as exc:
        report.findings.append(Finding("parse", str(exc)))
        return report
    report.findings += static_findings(modules)
    merged = merged_graph(modules)
    report.counts = entity_count(merged)
    if data is not None:
        data_findings = check_simple_properties(merged + data)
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
    """The individuals of several RDF files in one graph; a missing or broken file raises LoadError.

    Each file's format is the one its suffix names (:mod:`sss_kb.formats`), else Turtle.

    Parameters
    ----------
    files : iterable of str or Path
        The RDF files to read.

    Returns
    -------
    data : rdflib.Graph
        The triples of all the files.

    Raises
    ------
    sss_kb.store.LoadError
        When a file is missing or cannot be parsed.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ttl, nt = Path(tmp) / "rooms.ttl", Path(tmp) / "walls.nt"
    ...     _ = ttl.write_text("<urn:ex:room1> a <urn:ex:Room> .")
    ...     _ = nt.write_text("<urn:ex:wall1> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <urn:ex:Wall> .")
    ...     data = data_graph_from_files([ttl, nt])
    >>> sorted(str(s) for s in data.subjects())
    ['urn:ex:room1', 'urn:ex:wall1']
    """
    from ..formats import rdf_format_for_suffix
    from ..store import LoadError

    data = Graph()
    for f in files:
        fmt = rdf_format_for_suffix(Path(f).suffix)
        try:
            data.parse(f, format=fmt.rdflib if fmt else "turtle")
        except FileNotFoundError:
            raise LoadError(f"{f}: no such file") from None
        except Exception as exc:
            raise LoadError(f"{f}: cannot parse: {exc}") from None
    return data

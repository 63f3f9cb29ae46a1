"""The static checks of the ontology: module headers, annotations, the simple-property rule.

:mod:`sss_kb.ontology.report` adds the reasoners to them for `sss ontology check`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rdflib import Graph, URIRef
from rdflib.collection import Collection
from rdflib.namespace import DCTERMS, OWL, RDF, RDFS, SKOS

from ..vocab import IAO_DEFINITION, RCC8_PROPERTIES, VERSION
from .modules import load_modules, merged_graph, module_iri


@dataclass
class Finding:
    """One problem found by a check; ``subjects`` are the IRIs involved."""

    check: str
    message: str
    subjects: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return f"[{self.check}] {self.message}"


_ENTITY_TYPES = (OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty)


def check_module_headers(modules: dict[str, Graph]) -> list[Finding]:
    """Each module has one owl:Ontology with a stable IRI, a dated version IRI, title, description, licence.

    Parameters
    ----------
    modules : dict of str to rdflib.Graph
        Parsed modules by short name (:func:`~sss_kb.ontology.modules.load_modules`).

    Returns
    -------
    findings : list of Finding
        One per missing or wrong header item; empty when every header is complete.

    Examples
    --------
    >>> check_module_headers(load_modules())
    []
    >>> [str(f) for f in check_module_headers({"rcc8": Graph()})]
    ['[header] rcc8.ttl must declare exactly one owl:Ontology <https://w3id.org/sss/ontology/rcc8>, found []']
    """
    findings = []
    for name, g in modules.items():
        onts = list(g.subjects(RDF.type, OWL.Ontology))
        iri = URIRef(module_iri(name))
        if onts != [iri]:
            findings.append(Finding("header", f"{name}.ttl must declare exactly one owl:Ontology <{iri}>, "
                                    f"found {onts}", [str(iri)]))
            continue
        version = g.value(iri, OWL.versionIRI)
        if version is None or VERSION not in str(version):
            findings.append(Finding("header", f"{name}.ttl: owl:versionIRI missing or not dated {VERSION}", [str(iri)]))
        for p in (DCTERMS.title, DCTERMS.description, DCTERMS.license):
            if g.value(iri, p) is None:
                findings.append(Finding("header", f"{name}.ttl: {p.n3(g.namespace_manager)} missing", [str(iri)]))
    return findings


def check_annotations(graph: Graph) -> list[Finding]:
    """Every declared class and property (external ones included) has a label, a skos and an IAO definition.

    Parameters
    ----------
    graph : rdflib.Graph
        The ontology, usually all modules merged (:func:`~sss_kb.ontology.modules.merged_graph`).

    Returns
    -------
    findings : list of Finding
        One per missing annotation of a named class or property.

    Examples
    --------
    >>> g = Graph().parse(format="turtle", data="@prefix owl: <http://www.w3.org/2002/07/owl#> . "
    ...     "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . "
    ...     "<urn:ex:Room> a owl:Class ; rdfs:label 'room'@en .")
    >>> [str(f) for f in check_annotations(g)]
    ['[annotation] urn:ex:Room has no skos:definition', '[annotation] urn:ex:Room has no obo:IAO_0000115']
    """
    findings = []
    for t in _ENTITY_TYPES:
        for e in set(graph.subjects(RDF.type, t)):
            if not isinstance(e, URIRef):
                continue
            for p, name in ((RDFS.label, "rdfs:label"), (SKOS.definition, "skos:definition"),
                            (IAO_DEFINITION, "obo:IAO_0000115")):
                if graph.value(e, p) is None:
                    findings.append(Finding("annotation", f"{e} has no {name}", [str(e)]))
    return findings


def non_simple_properties(graph: Graph) -> set[URIRef]:
    """Object properties that are not simple in the sense of OWL 2 DL.

    A property is non-simple when it is transitive, is the super-property of a
    property chain, or has a non-simple sub-property (inverses count both ways).

    Parameters
    ----------
    graph : rdflib.Graph
        The ontology, with any data.

    Returns
    -------
    properties : set of rdflib.URIRef
        The non-simple properties (blank nodes left out).

    Examples
    --------
    >>> g = Graph().parse(format="turtle", data="@prefix owl: <http://www.w3.org/2002/07/owl#> . "
    ...     "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . "
    ...     "<urn:ex:partOf> a owl:TransitiveProperty ; rdfs:subPropertyOf <urn:ex:inside> .")
    >>> sorted(str(p) for p in non_simple_properties(g))
    ['urn:ex:inside', 'urn:ex:partOf']
    """
    inverse: dict = {}
    for a, b in graph.subject_objects(OWL.inverseOf):
        inverse.setdefault(a, set()).add(b)
        inverse.setdefault(b, set()).add(a)
    subs: dict = {}
    for sub, sup in graph.subject_objects(RDFS.subPropertyOf):
        subs.setdefault(sup, set()).add(sub)
    for a, b in graph.subject_objects(OWL.equivalentProperty):
        subs.setdefault(a, set()).add(b)
        subs.setdefault(b, set()).add(a)
    seeds = set(graph.subjects(RDF.type, OWL.TransitiveProperty)) | set(graph.subjects(OWL.propertyChainAxiom, None))
    non_simple = set()
    stack = list(seeds)
    while stack:
        p = stack.pop()
        if p in non_simple:
            continue
        non_simple.add(p)
        stack.extend(inverse.get(p, ()))
        # every super-property of a non-simple property is non-simple
        for sup, children in subs.items():
            if p in children:
                stack.append(sup)
    return {p for p in non_simple if isinstance(p, URIRef)}


def properties_needing_simplicity(graph: Graph) -> set[URIRef]:
    """Properties used where OWL 2 DL allows only simple ones."""
    needed = set()
    for t in (OWL.IrreflexiveProperty, OWL.AsymmetricProperty, OWL.FunctionalProperty,
              OWL.InverseFunctionalProperty):
        needed |= {p for p in graph.subjects(RDF.type, t) if (p, RDF.type, OWL.ObjectProperty) in graph}
    for a, b in graph.subject_objects(OWL.propertyDisjointWith):
        needed |= {a, b}
    for node in graph.subjects(RDF.type, OWL.AllDisjointProperties):
        members = graph.value(node, OWL.members)
        if members is not None:
            needed |= set(Collection(graph, members))
    for r in graph.subjects(RDF.type, OWL.Restriction):
        counted = any(graph.value(r, p) is not None for p in (OWL.cardinality, OWL.minCardinality,
                                                             OWL.maxCardinality, OWL.qualifiedCardinality,
                                                             OWL.minQualifiedCardinality, OWL.maxQualifiedCardinality))
        if counted or graph.value(r, OWL.hasSelf) is not None:
            p = graph.value(r, OWL.onProperty)
            if p is not None:
                needed.add(p)
    return {p for p in needed if isinstance(p, URIRef)}


def rcc8_properties(graph: Graph) -> set[URIRef]:
    """The SSS RCC8 base relations: sub-properties of a GeoSPARQL rcc8 property."""
    return {p for p in RCC8_PROPERTIES if (p, RDF.type, OWL.ObjectProperty) in graph}


def check_simple_properties(graph: Graph) -> list[Finding]:
    """The simple-property rule: no RCC8 relation, nor any property in a DL-restricted axiom, is non-simple.

    Parameters
    ----------
    graph : rdflib.Graph
        The ontology, with any data.

    Returns
    -------
    findings : list of Finding

    Examples
    --------
    >>> g = Graph().parse(format="turtle", data="@prefix owl: <http://www.w3.org/2002/07/owl#> . "
    ...     "<https://w3id.org/sss/ontology#NTPP> a owl:ObjectProperty, owl:TransitiveProperty .")
    >>> [f.check for f in check_simple_properties(g)]
    ['simple-property']
    """
    findings = []
    non_simple = non_simple_properties(graph)
    for p in sorted(rcc8_properties(graph) & non_simple):
        findings.append(Finding("simple-property", f"RCC8 relation {p} is transitive or the target of a property "
                                "chain; composition belongs to the RCC8 reasoner, not to OWL", [str(p)]))
    for p in sorted((properties_needing_simplicity(graph) & non_simple) - rcc8_properties(graph)):
        findings.append(Finding("simple-property", f"{p} is non-simple but used in a disjointness, irreflexivity, "
                                "asymmetry, functionality or cardinality axiom (not OWL 2 DL)", [str(p)]))
    return findings


def static_findings(modules: dict[str, Graph] | None = None) -> list[Finding]:
    """Header, annotation and simple-property findings for the ontology's modules.

    Parameters
    ----------
    modules : dict of str to rdflib.Graph, optional
        Parsed modules by short name, the top module included; read from ``ontology/`` when None.

    Returns
    -------
    findings : list of Finding
        Those of :func:`check_module_headers`, then of :func:`check_annotations` and
        :func:`check_simple_properties` on the merged modules.

    Examples
    --------
    >>> static_findings()
    []
    """
    modules = modules or load_modules()
    merged = merged_graph(modules)
    findings = check_module_headers(modules)
    findings += check_annotations(merged)
    findings += check_simple_properties(merged)
    return findings


def entity_count(graph: Graph) -> dict[str, int]:
    """How many classes, properties and named individuals the graph declares (for reports).

    Parameters
    ----------
    graph : rdflib.Graph
        The ontology, with any data.

    Returns
    -------
    counts : dict of str to int
        The number of named classes, object properties, datatype properties and named individuals.

    Examples
    --------
    >>> g = Graph().parse(format="turtle", data="@prefix owl: <http://www.w3.org/2002/07/owl#> . "
    ...     "<urn:ex:Room> a owl:Class . <urn:ex:inside> a owl:ObjectProperty . "
    ...     "<urn:ex:room1> a owl:NamedIndividual, <urn:ex:Room> .")
    >>> entity_count(g)
    {'classes': 1, 'object properties': 1, 'datatype properties': 0, 'individuals': 1}
    """
    return {
        "classes": len({c for c in graph.subjects(RDF.type, OWL.Class) if isinstance(c, URIRef)}),
        "object properties": len(set(graph.subjects(RDF.type, OWL.ObjectProperty))),
        "datatype properties": len(set(graph.subjects(RDF.type, OWL.DatatypeProperty))),
        "individuals": len(set(graph.subjects(RDF.type, OWL.NamedIndividual))),
    }

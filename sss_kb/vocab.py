"""Namespaces, the IRIs of the knowledge base's named graphs, and the RCC8 relations as properties."""

import re
from importlib import resources

from rdflib import Namespace

from .qstrr.relations import NAMES as RCC8_NAMES

SSS = Namespace("https://w3id.org/sss/ontology#")
GEO = Namespace("http://www.opengis.net/ont/geosparql#")
SOSA = Namespace("http://www.w3.org/ns/sosa/")
PROV = Namespace("http://www.w3.org/ns/prov#")
CORA = Namespace("http://purl.org/ieee1872-owl/cora-bare#")
OBO = Namespace("http://purl.obolibrary.org/obo/")
IAO_DEFINITION = OBO["IAO_0000115"]

ONTOLOGY_IRI = "https://w3id.org/sss/ontology"


def _ontology_version() -> str:
    """The release date that ``ontology/sss.ttl`` states as its ``owl:versionInfo``: one place to change it."""
    text = (resources.files("sss_kb.ontology_files") / "sss.ttl").read_text(encoding="utf-8")
    found = re.search(r'owl:versionInfo\s+"(\d{4}-\d{2}-\d{2})"', text)
    if found is None:
        raise RuntimeError("ontology/sss.ttl states no dated owl:versionInfo")
    return found.group(1)


VERSION = _ontology_version()
VERSION_IRI = f"{ONTOLOGY_IRI}/{VERSION}"

# Data (individuals) minted by SSS live under this base.
DATA = Namespace("https://w3id.org/sss/data/")

GRAPH_BASE = "https://w3id.org/sss/graph/"
ONTOLOGY_GRAPH = GRAPH_BASE + "ontology"
INFERRED_GRAPH = GRAPH_BASE + "inferred"
# which rule inferred each fact, and from which facts: RDF reification, kept apart from the OWL facts
INFERRED_PROVENANCE_GRAPH = INFERRED_GRAPH + "/provenance"
RULES = Namespace("https://w3id.org/sss/rules#")
INGEST_GRAPH_BASE = GRAPH_BASE + "ingest/"
# the site as the scans together show it: one individual per object, with its latest geometry
SITE_GRAPH = GRAPH_BASE + "site"
# an ingest that replaces graphs commits their new content here first; hidden from readers (sss_kb.store)
STAGING_GRAPH_BASE = GRAPH_BASE + "staging/"
# the class of each finer kind of object (extractors.kinds.KINDS) that has one of its own; ground,
# building and other are their area's class
CLASS_OF_KIND = {"tree": "Tree", "bush": "Bush", "vehicle": "Vehicle", "pole": "Pole", "cable": "Cable",
                 "debris heap": "DebrisHeap"}

PREFIXES = {
    "sss": str(SSS),
    "geo": str(GEO),
    "sosa": str(SOSA),
    "prov": str(PROV),
    "cora": str(CORA),
    "obo": str(OBO),
    "data": str(DATA),
    "rules": str(RULES),
    "owl": "http://www.w3.org/2002/07/owl#",
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "xsd": "http://www.w3.org/2001/XMLSchema#",
    "skos": "http://www.w3.org/2004/02/skos/core#",
    "dcterms": "http://purl.org/dc/terms/",
}

SPARQL_PREFIXES = "".join(f"PREFIX {p}: <{iri}>\n" for p, iri in PREFIXES.items())

# The RCC8 base relations as properties, in the order the calculus numbers them (RCC8_NAMES):
# SSS's own, sss:DC ... sss:NTPPi, and the GeoSPARQL ones they refine, geo:rcc8dc ... geo:rcc8ntppi.
RCC8_PROPERTIES = tuple(SSS[n] for n in RCC8_NAMES)
GEO_RCC8_PROPERTIES = tuple(GEO["rcc8" + n.lower()] for n in RCC8_NAMES)

"""What a team at the command post states about a building: that it has been checked, its use, and the
live victims found in it. The statements go to the command post's graph in one update, which also
takes away what any ingest said before of the building's check or use (the latest word stands, and
``sss:isChecked`` has one value) and the live victims the command post stated before; the rules then
run again, so that the victim probability and the triage follow.

Examples
--------
>>> from sss_kb.demo import load_demo_scene
>>> from sss_kb.store import KnowledgeBase
>>> kb = KnowledgeBase()
>>> _ = load_demo_scene(kb)
>>> b = "https://w3id.org/sss/data/building-2"
>>> state_building(kb, b, checked=True)["victim_probability"]
'NoVictims'
"""

from __future__ import annotations

import datetime as dt

from .store import KnowledgeBaseError
from .vocab import DATA, INGEST_GRAPH_BASE, SPARQL_PREFIXES, SSS

COMMAND_POST_GRAPH = INGEST_GRAPH_BASE + "command-post"
MAX_VICTIMS = 10_000


def building_uses(kb) -> list[dict]:
    """The uses a building may be given: every subclass of ``sss:Building`` but the debris heap, with its
    label; each ``use`` (the class's local name) and ``label``.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    uses : list of dict

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> kb.ensure_ontology()
    True
    >>> "ResidentialBuilding" in [u["use"] for u in building_uses(kb)]
    True
    """
    rows = kb.query(SPARQL_PREFIXES + """SELECT ?c (SAMPLE(?l) AS ?label) WHERE {
        ?c rdfs:subClassOf+ sss:Building . FILTER (isIRI(?c) && ?c != sss:DebrisHeap)
        OPTIONAL { ?c rdfs:label ?l FILTER (LANGMATCHES(LANG(?l), "en")) } } GROUP BY ?c ORDER BY ?c""")
    sss = str(SSS)
    return [{"use": r["c"].value[len(sss):], "label": r["label"].value if r["label"] is not None else None}
            for r in rows if r["c"].value.startswith(sss)]


def state_building(kb, building: str, *, checked: bool | None = None, use: str | None = None,
                   live_victims: int | None = None, rules: bool = True) -> dict:
    """State what the command post knows of ``building`` and run the rules again.

    Parameters
    ----------
    kb : KnowledgeBase
    building : str
        IRI of a building of the site.
    checked : bool, optional
        A team has searched it (``sss:isChecked``, with ``sss:checkedAt`` now).
    use : str, optional
        Its use, a class of :func:`building_uses` (``ResidentialBuilding``, ``SchoolBuilding``, ...).
    live_victims : int, optional
        How many live victims were found in it (``sss:LiveVictim`` individuals located in it).
    rules : bool, optional
        Run the inference rules afterwards.

    Returns
    -------
    building : dict
        The building as :func:`~sss_kb.objects.list_objects` gives it, after the rules.

    Raises
    ------
    KnowledgeBaseError
        Not a building of the site, an unknown use, or a count out of range.
    """
    from .mapping import iri, literal
    from .objects import list_objects

    try:
        node = iri(building)
    except ValueError as exc:
        raise KnowledgeBaseError(str(exc)) from None
    if not kb.query(SPARQL_PREFIXES + f"ASK {{ {node} a/rdfs:subClassOf* sss:Building }}"):
        raise KnowledgeBaseError(f"{node} is not a building of the site")
    if use is not None and use not in {u["use"] for u in building_uses(kb)}:
        raise KnowledgeBaseError(f"unknown building use {use!r}; expected one of "
                                 f"{', '.join(u['use'] for u in building_uses(kb))}")
    if live_victims is not None and not 0 <= live_victims <= MAX_VICTIMS:
        raise KnowledgeBaseError(f"live victims must be a count from 0 to {MAX_VICTIMS}, not {live_victims}")
    xsd = "http://www.w3.org/2001/XMLSchema#"
    graph = f"<{COMMAND_POST_GRAPH}>"
    delete, insert, where = [], [], []
    # what any ingest said of its check or use gives way: the command post's word is the latest
    ingest = f'FILTER (STRSTARTS(STR(?g), "{INGEST_GRAPH_BASE}"))'
    if checked is not None:
        delete.append(f"GRAPH ?g {{ {node} sss:isChecked ?checked }} GRAPH ?h {{ {node} sss:checkedAt ?at }}")
        where.append(f"OPTIONAL {{ GRAPH ?g {{ {node} sss:isChecked ?checked }} {ingest} }} "
                     f"OPTIONAL {{ GRAPH ?h {{ {node} sss:checkedAt ?at }} {ingest.replace('?g', '?h')} }}")
        now = dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat()
        insert.append(f"{node} sss:isChecked {literal(str(checked).lower(), f'<{xsd}boolean>')} ."
                      + (f" {node} sss:checkedAt {literal(now, f'<{xsd}dateTime>')} ." if checked else ""))
    if use is not None:
        delete.append(f"GRAPH ?k {{ {node} a ?use }}")
        where.append(f"OPTIONAL {{ GRAPH ?k {{ {node} a ?use }} ?use rdfs:subClassOf+ sss:Building "
                     f"FILTER (?use != sss:DebrisHeap) {ingest.replace('?g', '?k')} }}")
        insert.append(f"{node} a sss:{use} .")
    if live_victims is not None:
        delete.append(f"GRAPH {graph} {{ ?victim ?vp ?vo }}")
        where.append(f"OPTIONAL {{ GRAPH {graph} {{ ?victim sss:victimLocatedIn {node} ; ?vp ?vo }} }}")
        stem = building.rsplit("/", 1)[-1]
        for k in range(live_victims):
            v = f"<{DATA}victim/{stem}-{k + 1}>"
            insert.append(f"{v} a sss:LiveVictim , <http://www.w3.org/2002/07/owl#NamedIndividual> ; "
                          f"sss:victimLocatedIn {node} .")
    if checked is None and use is None and live_victims is None:
        raise KnowledgeBaseError("state at least one of checked, use and live_victims")
    # one request, so one transaction: what the command post said before about it goes with what it says now
    kb.update(SPARQL_PREFIXES + f"""DELETE {{ {' '.join(delete)} }}
        INSERT {{ GRAPH {graph} {{ {' '.join(insert)} }} }} WHERE {{ {' '.join(where)} }}""")
    if rules:
        from .rules import run_rules

        run_rules(kb)
    found = [o for o in list_objects(kb) if o["iri"] == building]
    return found[0] if found else {"iri": building}


__all__ = ["COMMAND_POST_GRAPH", "building_uses", "state_building"]

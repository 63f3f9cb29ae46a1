"""SPARQL engine benchmark: Oxigraph (what SSS uses) against rdflib's own engine.

The same join + GROUP BY over the same synthetic scene, answered by both in
one run. Prints the times and the ratio rdflib / Oxigraph, then Oxigraph's
time alone on a larger scene.

    python bench/sparql_engine.py [--buildings N] [--large N]
"""

from __future__ import annotations

import argparse
import random

import pyoxigraph as ox
import rdflib

from timing import best_of  # bench/timing.py: the script's own folder is on the path

SSS = "https://w3id.org/sss/ontology#"
DATA = "https://w3id.org/sss/data/"
LEVELS = ["NoDamage", "LightDamage", "MediumDamage", "HeavyDamage", "Collapsed"]
USES = ["ResidentialBuilding", "SchoolBuilding", "OfficeBuilding", "ChurchBuilding", "HospitalBuilding"]

QUERY = f"""
PREFIX sss: <{SSS}>
SELECT ?use ?damage (COUNT(?b) AS ?n) (AVG(?levels) AS ?meanLevels) WHERE {{
  ?b a ?use ; sss:hasDamageLevel ?damage ; sss:isChecked false ; sss:buildingLevels ?levels ; sss:EC ?g .
  ?g a sss:Ground .
  ?damage sss:damageRank ?rank .
  FILTER(?rank >= 2)
}} GROUP BY ?use ?damage ORDER BY ?use ?damage
"""


def scene_ntriples(buildings: int, seed: int = 0) -> str:
    rnd = random.Random(seed)
    lines = []
    for k, level in enumerate(LEVELS):
        lines.append(f'<{SSS}{level}> <{SSS}damageRank> "{k}"^^<http://www.w3.org/2001/XMLSchema#integer> .')
    grounds = [f"<{DATA}ground-{k}>" for k in range(max(1, buildings // 50))]
    for g in grounds:
        lines.append(f"{g} <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <{SSS}Ground> .")
    for i in range(buildings):
        b = f"<{DATA}building-{i}>"
        lines += [
            f"{b} <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <{SSS}{rnd.choice(USES)}> .",
            f"{b} <{SSS}hasDamageLevel> <{SSS}{rnd.choice(LEVELS)}> .",
            f'{b} <{SSS}isChecked> "{str(rnd.random() < 0.3).lower()}"^^<http://www.w3.org/2001/XMLSchema#boolean> .',
            f'{b} <{SSS}buildingLevels> "{rnd.randint(1, 8)}"^^<http://www.w3.org/2001/XMLSchema#integer> .',
            f"{b} <{SSS}EC> {rnd.choice(grounds)} .",
        ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=600, help="buildings in the scene (5 triples each)")
    ap.add_argument("--large", type=int, default=30000, help="buildings for the Oxigraph-only run")
    args = ap.parse_args(argv)

    nt = scene_ntriples(args.buildings)
    store = ox.Store()
    store.load(nt, format=ox.RdfFormat.N_TRIPLES)
    g = rdflib.Graph().parse(data=nt, format="nt")

    t_ox, ox_rows = best_of(lambda: [tuple(t.value for t in row) for row in store.query(QUERY)], 5)
    t_rdf, rdf_rows = best_of(lambda: [tuple(str(t) for t in row) for row in g.query(QUERY)], 1)
    same = [r[:3] for r in ox_rows] == [r[:3] for r in rdf_rows]
    print(f"SPARQL join + GROUP BY over {len(g)} triples ({args.buildings} buildings)")
    print(f"  rdflib engine (baseline): {t_rdf * 1000:9.1f} ms")
    print(f"  Oxigraph (SSS):           {t_ox * 1000:9.1f} ms")
    print(f"  speed-up: {t_rdf / t_ox:.0f}x   same answers: {same}")

    big = ox.Store()
    big.load(scene_ntriples(args.large, seed=1), format=ox.RdfFormat.N_TRIPLES)
    t_big, rows = best_of(lambda: list(big.query(QUERY)), 3)
    print(f"  Oxigraph on {len(big)} triples: {t_big * 1000:.1f} ms ({len(rows)} groups); "
          "rdflib not run at this size")


if __name__ == "__main__":
    main()

"""Scenes for the rules: buildings that hold every combination of the rules' inputs, at any size.

The tests read the rules' truth tables off them, and ``bench/rules.py`` times the
rules and the shapes on 1k to 100k of them.
"""

from __future__ import annotations

import itertools

from ..vocab import DATA, SSS

DAMAGE_LEVELS = ("NoDamage", "LightDamage", "MediumDamage", "HeavyDamage", "Collapsed")
# a use the victim rule's Q3 answers yes for, and one it answers no for, each by a leaf class and a parent
USES = ("ResidentialBuilding", "SchoolBuilding", "PublicBuilding", "CommercialBuilding", "OfficeBuilding")
HEIGHT_LOSSES = (0.05, 0.15, 0.3, 0.6)


def input_combinations(*, unstated: bool = True) -> list[dict]:
    """Every combination of the victim probability and damage update rules' inputs.

    Parameters
    ----------
    unstated : bool, optional
        Also leave each input unstated in turn (None), as a scan leaves use and damage.

    Returns
    -------
    combinations : list of dict
        Keys ``damage``, ``checked``, ``use`` (local names of ``sss:``, or None) and ``loss`` (a height
        loss, or None; only with an unstated damage level, which the damage update then sets).

    Examples
    --------
    >>> len(input_combinations(unstated=False)), len(input_combinations())
    (50, 180)
    """
    damages = DAMAGE_LEVELS + ((None,) if unstated else ())
    checks = (True, False) + ((None,) if unstated else ())
    uses = USES + ((None,) if unstated else ())
    out = []
    for damage, checked, use in itertools.product(damages, checks, uses):
        losses = (None,) + HEIGHT_LOSSES if damage is None else (None,)
        for loss in losses:
            out.append({"damage": damage, "checked": checked, "use": use, "loss": loss})
    return out


def rules_scene(n_buildings: int | None = None, *, time: str = "Daytime", unstated: bool = True,
                worksites: bool = True, combinations: list[dict] | None = None) -> tuple[str, list[dict]]:
    """A scene of buildings with the rules' inputs, as N-Triples, and the inputs of each building.

    Parameters
    ----------
    n_buildings : int, optional
        How many buildings; they cycle through :func:`input_combinations`. One of each when None.
    time : {"Daytime", "Night"}, optional
        The scenario's disaster time.
    unstated : bool, optional
        Include the combinations with an unstated input.
    worksites : bool, optional
        Give every fourth building a worksite, with a live victim, a void size and a rescue effort in turn.
    combinations : list of dict, optional
        The inputs to cycle through, as :func:`input_combinations` gives them; all of those when None.

    Returns
    -------
    ntriples : str
    buildings : list of dict
        Per building: its ``iri`` and its inputs, as :func:`input_combinations` gives them.

    Examples
    --------
    >>> nt, buildings = rules_scene(3)
    >>> len(buildings), buildings[0]["iri"]
    (3, 'https://w3id.org/sss/data/rules-scene/building-0')
    >>> nt.count(" .\\n") > 10
    True
    """
    if time not in ("Daytime", "Night"):
        raise ValueError(f"the disaster time is Daytime or Night, got {time!r}")
    combos = input_combinations(unstated=unstated) if combinations is None else combinations
    n = len(combos) if n_buildings is None else n_buildings
    base = f"{DATA}rules-scene/"
    s = f"<{SSS}"
    rdf_type = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"
    xsd = "http://www.w3.org/2001/XMLSchema#"
    lines = [f"<{base}scenario> {rdf_type} {s}Scenario> .", f"<{base}scenario> {s}disasterTime> {s}{time}> ."]
    buildings = []
    for i in range(n):
        combo = dict(combos[i % len(combos)])
        b = f"<{base}building-{i}>"
        combo["iri"] = b[1:-1]
        buildings.append(combo)
        lines.append(f"{b} {rdf_type} {s}{combo['use'] or 'Building'}> .")
        if combo["damage"]:
            lines.append(f"{b} {s}hasDamageLevel> {s}{combo['damage']}> .")
        if combo["loss"] is not None:
            lines.append(f'{b} {s}estimatedDamageLevel> {s}LightDamage> .')
            lines.append(f'{b} {s}heightLoss> "{combo["loss"]}"^^<{xsd}double> .')
        if combo["checked"] is not None:
            lines.append(f'{b} {s}isChecked> "{str(combo["checked"]).lower()}"^^<{xsd}boolean> .')
            if combo["checked"]:
                lines.append(f'{b} {s}checkedAt> "2026-12-13T10:00:00Z"^^<{xsd}dateTime> .')
        if worksites and i % 4 == 0:
            w = f"<{base}worksite-{i}>"
            k = (i // 4) % 6
            lines += [f"{w} {rdf_type} {s}Worksite> .", f"{w} {s}worksiteStructure> {b} .",
                      f"{w} {s}rescueEffort> {s}{'SmallRescueEffort' if k % 2 == 0 else 'LargeRescueEffort'}> ."]
            if k < 2:
                v = f"<{base}victim-{i}>"
                lines += [f"{v} {rdf_type} {s}LiveVictim> .", f"{v} {s}victimLocatedIn> {b} ."]
            else:
                lines.append(f"{w} {s}voidSize> {s}{'BigVoids' if k < 4 else 'SmallVoids'}> .")
    return "\n".join(lines) + "\n", buildings


__all__ = ["DAMAGE_LEVELS", "HEIGHT_LOSSES", "USES", "input_combinations", "rules_scene"]

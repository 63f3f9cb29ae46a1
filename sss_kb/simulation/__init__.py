"""The semantic simulator: actors move through the site's boxes and their RCC8 transitions become
timestamped events in the knowledge base; hypotheses (a building collapsing) are tried on a copy.

:mod:`.motion` moves the actors and finds the transitions, :mod:`.debris` lets a building fall in a
physics engine (pybullet), and :mod:`.run` reads the site from the knowledge base, stores the events
and answers the hypotheses.
"""

from .motion import NEIGHBOURS, Actor, ContactEvent, SimulationResult, neighbours, simulate

__all__ = ["NEIGHBOURS", "Actor", "ContactEvent", "SimulationResult", "neighbours", "simulate"]

"""GIS in: OpenStreetMap buildings and roads as HDM individuals (:mod:`.osm` reads, :mod:`.mapping` maps
and stores them)."""

from .mapping import OsmLoad, load_osm, osm_vocabulary
from .osm import OsmFeature, read_osm

__all__ = ["OsmFeature", "OsmLoad", "load_osm", "osm_vocabulary", "read_osm"]

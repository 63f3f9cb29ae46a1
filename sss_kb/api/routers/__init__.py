"""One ``APIRouter`` per resource of the API; :data:`ROUTERS` lists them in the order the app includes them."""

from . import consistency, export, graphs, health, ontology, rules, sparql

ROUTERS = (health.router, sparql.router, graphs.router, export.router, ontology.router, consistency.router,
           rules.router)

__all__ = ["ROUTERS"]

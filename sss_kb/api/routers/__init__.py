"""One ``APIRouter`` per resource of the API; :data:`OPEN_ROUTERS` and :data:`ROUTERS` (behind the read token)
list them in the order the app includes them."""

from . import (
    consistency,
    export,
    graphs,
    health,
    jobs,
    objects,
    ontology,
    planning,
    rules,
    simulation,
    sparql,
    store,
)

OPEN_ROUTERS = (health.router,)   # answers without a token, for monitors
ROUTERS = (sparql.router, store.router, objects.router, planning.router, simulation.router, jobs.router, graphs.router,
           export.router, ontology.router, consistency.router, rules.router)

__all__ = ["OPEN_ROUTERS", "ROUTERS"]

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
    page,
    planning,
    rules,
    simulation,
    sparql,
    store,
)

OPEN_ROUTERS = (health.router, page.router)   # answer without a token: monitors, and the page itself
ROUTERS = (sparql.router, store.router, objects.router, planning.router, simulation.router, jobs.router, graphs.router,
           export.router, ontology.router, consistency.router, rules.router, page.data_router)

__all__ = ["OPEN_ROUTERS", "ROUTERS"]

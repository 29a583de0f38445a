"""Grid A*: one compiled engine, the variants by name, and the searcher that runs them.

    from picksim.planner.grid.astar import GridSearcher, plan
    result = plan(blocked, (0, 0), (40, 12), "pruned")   # blocked: bool array, True = obstacle
    result.status, result.path, result.cost, result.expanded, result.generated, result.seconds

Variants (`VARIANTS`, see `variants`): classic, octile, weighted, angle-cosine, pruned (the
default, "improved A*"). Grids: 2D 4/8-connected, 3D 6/26-connected; diagonal steps cost
sqrt(2) / sqrt(3) and never cut a blocked corner. OPEN orders by f, then larger g, then larger
cell index (`heap`). Bad cells or budgets give Status.BAD_INPUT with a reason, never an exception.
`GridSearcher` keeps one set of work arrays: use one per thread.
"""

from picksim.planner.grid.astar.search import GridSearcher, plan
from picksim.planner.grid.astar.variants import VARIANTS, Variant, get_variant

__all__ = ["VARIANTS", "GridSearcher", "Variant", "get_variant", "plan"]

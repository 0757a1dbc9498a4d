"""Evolutionary algorithms (ask/tell, no evaluation inside) and GAOT's operators.

``ALGORITHMS`` maps a config's ``algorithm`` name to its (params class, algorithm class); each
algorithm class is an :class:`AskTell` (one a file), and one whose tell takes behaviour
descriptors a :class:`QualityDiversity`.
"""

from .archive import ArchiveParams, ArchiveSearch, GridArchive
from .base import AskTell, EvalRequest, GenerationStats, QualityDiversity, population_stats
from .cma_me import CmaMe, CmaMeParams
from .gaot import GaotGA, GaotParams
from .map_elites import MapElites, MapElitesParams
from .operators import (
    arith_xover,
    boundary_mutation,
    heuristic_xover,
    multi_nonunif_mutation,
    nonunif_delta,
    nonunif_mutation,
    simple_xover,
    unif_mutation,
)
from .ribs_cma_me import RibsCmaMe, RibsCmaMeParams
from .selection import norm_geom_probabilities, norm_geom_select, range_proportional_probabilities
from .steady_state import SteadyStateEA, SteadyStateParams

ALGORITHMS = {
    "gaot": (GaotParams, GaotGA),
    "steady_state": (SteadyStateParams, SteadyStateEA),
    "map_elites": (MapElitesParams, MapElites),
    "cma_me": (CmaMeParams, CmaMe),
    "ribs_cma_me": (RibsCmaMeParams, RibsCmaMe),
}

__all__ = [
    "ALGORITHMS",
    "ArchiveParams",
    "ArchiveSearch",
    "AskTell",
    "CmaMe",
    "CmaMeParams",
    "GridArchive",
    "RibsCmaMe",
    "RibsCmaMeParams",
    "MapElites",
    "MapElitesParams",
    "QualityDiversity",
    "EvalRequest",
    "GaotGA",
    "GaotParams",
    "GenerationStats",
    "SteadyStateEA",
    "SteadyStateParams",
    "arith_xover",
    "boundary_mutation",
    "heuristic_xover",
    "multi_nonunif_mutation",
    "nonunif_delta",
    "nonunif_mutation",
    "norm_geom_probabilities",
    "norm_geom_select",
    "population_stats",
    "range_proportional_probabilities",
    "simple_xover",
    "unif_mutation",
]

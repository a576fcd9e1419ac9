"""Reading and checking documents: one table of kinds (``kinds``), structural checks shared by
every kind (``structure``), one semantic checker per kind (``plan``, ``domain``, ``scene``,
``detections``) with one signature, and the loaders commands use (``load``)."""

from .detections import check_detections
from .domain import check_domain, check_plan_against_domain
from .kinds import KINDS, Kind, kind, published_schemas
from .load import (
    BLOCKING,
    FOON_TEXT_SUFFIXES,
    Document,
    LoadedPlans,
    document_from_data,
    load_data,
    load_document,
    load_plans,
    load_tracks,
    raise_first,
    read_document,
    scan,
)
from .plan import check_plan, normalised

__all__ = [
    "BLOCKING",
    "FOON_TEXT_SUFFIXES",
    "KINDS",
    "Document",
    "Kind",
    "LoadedPlans",
    "check_detections",
    "check_domain",
    "check_plan",
    "check_plan_against_domain",
    "document_from_data",
    "kind",
    "load_data",
    "load_document",
    "load_plans",
    "load_tracks",
    "normalised",
    "published_schemas",
    "raise_first",
    "read_document",
    "scan",
]

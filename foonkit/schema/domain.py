"""The domain model: object classes, states, action schemas and a dataset label mapping.

A domain is the declarative knowledge ``foonkit build`` and ``foonkit validate --domain`` use:

* ``objects``: each class with how many instances exist (``leg``: 4), its states, and the
  states it may start in (the first is the default).
* ``actions``: each action schema with its roles (role -> allowed object classes), which roles
  move, preconditions on unchanged roles (``requires``: the base must be upside down), and
  ``effects``: for each changed role a map pre-state -> post-state. The first entry of a map is
  the canonical step; other entries are tolerated irregular steps (a leg spun without being
  aligned first: real demonstrations skip steps). An effect that maps a state to itself leaves
  the object unchanged (it is handled, not transformed: rotating the table).
  ``primitive`` names the executor's primitive template.
* ``labels``: dataset label -> the action and the object class bound to each role;
  ``background`` labels (NA, other) never become units; ``foreign`` labels are known labels of
  the dataset that belong to other furniture (ignored, never an error).
* ``goal``: the assembled furniture: per object class the states its instances end in (the
  legs screwed into the top, the table standing upright). ``foonkit validate --domain`` warns
  when a plan stops short of it, and the decoder can use it as a prior.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import StrictModel

DOMAIN_SCHEMA_VERSION = "1.0"


class StateDecl(StrictModel):
    """One state an object class can be in; ``related`` names the other object's class."""

    label: str = Field(min_length=1)
    related: str | None = None


class ObjectClass(StrictModel):
    """An object class: instance count, states, allowed initial states (first = default)."""

    count: int = Field(default=1, ge=1, description="how many instances (leg: 4)")
    states: list[StateDecl] = Field(min_length=1)
    initial: list[str] = Field(min_length=1, description="allowed initial states, default first")
    description: str | None = None


class ActionSchema(StrictModel):
    """An action: roles, moving roles, preconditions, effects and the executor primitive."""

    roles: dict[str, list[str]] = Field(
        min_length=1, description="role -> object classes it may bind"
    )
    moving: list[str] = Field(default_factory=list, description="roles whose object is moved")
    requires: dict[str, list[str]] = Field(
        default_factory=dict, description="unchanged role -> states it must be in"
    )
    effects: dict[str, dict[str, str]] = Field(
        default_factory=dict,
        description="changed role -> {pre-state: post-state}; the first entry is canonical",
    )
    class_effects: dict[str, dict[str, dict[str, str]]] = Field(
        default_factory=dict,
        description="object class -> role -> {pre: post}: replaces effects[role] for that class",
    )
    primitive: str = Field(min_length=1, description="executor primitive template name")
    min_frames: int | None = Field(default=None, ge=1, description="shortest plausible segment")
    description: str | None = None


class LabelMapping(StrictModel):
    """A dataset label mapped to a domain action and the class bound to each role."""

    action: str = Field(min_length=1)
    roles: dict[str, str] = Field(min_length=1, description="role -> object class")


class GoalState(StrictModel):
    """The states an object class ends in when the furniture is assembled."""

    states: list[str] = Field(min_length=1, description="accepted final states (any of them)")
    count: int | None = Field(
        default=None,
        ge=1,
        description="instances that must end in one of them (default: every instance)",
    )


class Domain(StrictModel):
    """A domain file (YAML or JSON)."""

    schema_version: Literal["1.0"] = DOMAIN_SCHEMA_VERSION
    kind: Literal["domain"] = "domain"
    name: str = Field(min_length=1)
    description: str | None = None
    dataset: str | None = Field(default=None, description="dataset whose labels are mapped")
    furniture: str | None = Field(default=None, description="dataset furniture type")
    fps: float | None = Field(default=None, gt=0)
    min_frames: int = Field(default=8, ge=1, description="default shortest plausible segment")
    anchor: str | None = Field(default=None, description="object class poses are relative to")
    objects: dict[str, ObjectClass] = Field(min_length=1)
    actions: dict[str, ActionSchema] = Field(min_length=1)
    labels: dict[str, LabelMapping] = Field(default_factory=dict)
    background: list[str] = Field(default_factory=list, description="labels that are no action")
    foreign: list[str] = Field(
        default_factory=list, description="dataset labels of other furniture (ignored)"
    )
    goal: dict[str, GoalState] = Field(
        default_factory=dict,
        description="object class -> its final states in the assembled furniture (empty: none)",
    )


# --------------------------------------------------------------------------- domain facts
# The one place the domain's semantics are read: the checkers, the decoder, the assembler and
# the synthetic ground truth all ask these.


def state_labels(domain: Domain, cls: str) -> list[str]:
    """The declared states of object class ``cls``, in file order."""
    return [s.label for s in domain.objects[cls].states]


def related_of(domain: Domain, cls: str, state: str) -> str | None:
    """The class a state of ``cls`` relates to (``aligned`` -> ``table_top``), or None."""
    for s in domain.objects[cls].states:
        if s.label == state:
            return s.related
    return None


def effect_map(schema: ActionSchema, role: str, cls: str) -> dict[str, str] | None:
    """The {pre: post} map of ``role`` when it binds class ``cls``; None if the role is
    unchanged by the action."""
    per_class = schema.class_effects.get(cls, {})
    if role in per_class:
        return per_class[role]
    return schema.effects.get(role)


def canonical_effect(domain: Domain, action: str, role: str, cls: str) -> tuple[str, str] | None:
    """(pre-state, post-state) of the action's canonical step for ``role`` bound to ``cls``
    (the first entry of its effect that applies to the class); None when the role is
    unchanged."""
    emap = effect_map(domain.actions[action], role, cls)
    if emap is None:
        return None
    names = state_labels(domain, cls)
    for pre, post in emap.items():
        if pre in names:
            return pre, post
    return None

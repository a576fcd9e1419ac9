"""Hypothesis strategies for random but well-formed plans."""

from hypothesis import strategies as st

from foonkit.schema import ActionNode, FunctionalUnit, ObjectNode, Plan, State, UnitObject

LABELS = ["onion", "knife", "bowl", "Olive Oil", "cup", "leg", "table top"]
STATES = ["whole", "chopped", "empty", "in", "contains", "on", "upside down"]
CONTENTS = ["salt", "pepper", "water", "O2"]


@st.composite
def states(draw):
    label = draw(st.sampled_from(STATES))
    related = draw(st.none() | st.sampled_from(LABELS)) if label in ("in", "on") else None
    contents = (
        draw(st.lists(st.sampled_from(CONTENTS), min_size=1, max_size=3, unique=True))
        if label == "contains"
        else None
    )
    return State(label=label, related=related, contents=contents)


@st.composite
def plans(draw, max_objects=8, max_units=6):
    n = draw(st.integers(2, max_objects))
    objects = []
    for i in range(1, n + 1):
        sts = draw(st.lists(states(), max_size=2, unique_by=lambda s: s.label))
        objects.append(
            ObjectNode(
                id=f"o{i}",
                label=draw(st.sampled_from(LABELS)),
                instance=draw(st.none() | st.integers(1, 3)),
                states=sts,
            )
        )
    ids = [o.id for o in objects]
    units, actions = [], []
    for j in range(1, draw(st.integers(1, max_units)) + 1):
        ins = draw(st.lists(st.sampled_from(ids), min_size=1, max_size=3, unique=True))
        outs = draw(st.lists(st.sampled_from(ids), min_size=1, max_size=3, unique=True))
        actions.append(ActionNode(id=f"a{j}", label=draw(st.sampled_from(["chop", "pour", "mix"]))))
        units.append(
            FunctionalUnit(
                id=f"u{j}",
                action=f"a{j}",
                inputs=[UnitObject(object=o, moving=draw(st.booleans())) for o in ins],
                outputs=[UnitObject(object=o, moving=draw(st.booleans())) for o in outs],
            )
        )
    return Plan(kind="network", objects=objects, actions=actions, units=units)

"""The one Hypothesis strategy for random but well-formed plans.

``plans()`` draws labels and states from small fixed vocabularies (so identity levels collide
often); ``plans(free_text=True)`` draws free-form labels, contents, times, entities, success
rates, goals, categories and composite flags, everything FOON text can hold (the text
round-trip property).
"""

from hypothesis import strategies as st

from foonkit.schema import ActionNode, FunctionalUnit, ObjectNode, Plan, State, UnitObject

LABELS = ["onion", "knife", "bowl", "Olive Oil", "cup", "leg", "table top"]
STATES = ["whole", "chopped", "empty", "in", "contains", "on", "upside down"]
CONTENTS = ["salt", "pepper", "water", "O2"]

_words = (
    st.text(
        alphabet=st.sampled_from("abcdefgOhijklmnoprstuvwxyzO0123456789 -()'/&.:!*#"),
        min_size=1,
        max_size=12,
    )
    .map(str.strip)
    .filter(bool)
)
#: free-form labels FOON text can hold (no trailing composite star, no bracket at the start)
FREE_LABELS = _words.filter(lambda s: not s.endswith("*") and not s.startswith(("[", "{")))
FREE_ITEMS = _words.filter(lambda s: "," not in s)
FOON_TIMES = st.none() | st.sampled_from(["Assumed", "0:01", "1:10:25", "9.205", "Assume", "3:0s7"])


@st.composite
def states(draw, free_text=False):
    if free_text:
        return draw(
            st.builds(
                State,
                label=FREE_LABELS,
                related=st.none() | FREE_LABELS,
                contents=st.none() | st.lists(FREE_ITEMS, max_size=3),
            )
        )
    label = draw(st.sampled_from(STATES))
    related = draw(st.none() | st.sampled_from(LABELS)) if label in ("in", "on") else None
    contents = (
        draw(st.lists(st.sampled_from(CONTENTS), min_size=1, max_size=3, unique=True))
        if label == "contains"
        else None
    )
    return State(label=label, related=related, contents=contents)


def _object_label(draw, free_text: bool, instance: int | None) -> str:
    if not free_text:
        return draw(st.sampled_from(LABELS))
    label = draw(FREE_LABELS)
    if instance is None and "#" in label:  # "x#2" would read back as an instance
        label = label.replace("#", "").strip() or "x"
    return label


@st.composite
def plans(draw, free_text=False, max_objects=8, max_units=6):
    """A ``network`` plan with 2..max_objects objects (1.. with ``free_text``) and
    1..max_units units whose inputs and outputs are drawn from the objects."""
    n = draw(st.integers(1 if free_text else 2, max_objects))
    objects = []
    for i in range(1, n + 1):
        instance = draw(st.none() | st.integers(1, 4 if free_text else 3))
        sts = draw(
            st.lists(states(free_text), max_size=3 if free_text else 2, unique_by=lambda s: s.label)
        )
        extra = {}
        if free_text:
            extra = {
                "goal": draw(st.booleans()),
                "category": draw(st.none() | st.sampled_from(["0", "8", "23"])),
            }
        objects.append(
            ObjectNode(
                id=f"o{i}",
                label=_object_label(draw, free_text, instance),
                instance=instance,
                states=sts,
                **extra,
            )
        )
    ids = [o.id for o in objects]
    units, actions = [], []
    for j in range(1, draw(st.integers(1, max_units)) + 1):
        if free_text:
            refs = st.builds(UnitObject, object=st.sampled_from(ids), moving=st.booleans())
            ins = draw(st.lists(refs, min_size=1, max_size=3))
            outs = draw(st.lists(refs, min_size=1, max_size=3))
            action = ActionNode(
                id=f"a{j}",
                label=draw(FREE_LABELS),
                composite=draw(st.booleans()),
                start_time=draw(FOON_TIMES),
                end_time=draw(FOON_TIMES),
                entity=draw(st.none() | st.sampled_from(["robot", "human"])),
                success_rate=draw(st.none() | st.floats(0, 1)),
            )
        else:
            pick = st.lists(st.sampled_from(ids), min_size=1, max_size=3, unique=True)
            ins = [UnitObject(object=o, moving=draw(st.booleans())) for o in draw(pick)]
            outs = [UnitObject(object=o, moving=draw(st.booleans())) for o in draw(pick)]
            action = ActionNode(id=f"a{j}", label=draw(st.sampled_from(["chop", "pour", "mix"])))
        actions.append(action)
        units.append(FunctionalUnit(id=f"u{j}", action=f"a{j}", inputs=ins, outputs=outs))
    return Plan(kind="network", objects=objects, actions=actions, units=units)

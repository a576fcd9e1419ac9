"""The one builder of small plans in code, for the tests."""

from foonkit.schema import ActionNode, FunctionalUnit, ObjectNode, Plan, State, UnitObject


def obj(oid, label, *states, instance=None, goal=False, contents=None, related=None):
    """An object node; ``related`` gives every state that related object."""
    sts = [State(label=s, related=related) for s in states]
    if contents is not None:
        sts.append(State(label="contains", contents=list(contents)))
    return ObjectNode(id=oid, label=label, instance=instance, states=sts, goal=goal)


def unit(uid, aid, ins, outs, moving=()):
    return FunctionalUnit(
        id=uid,
        inputs=[UnitObject(object=o, moving=o in moving) for o in ins],
        action=aid,
        outputs=[UnitObject(object=o, moving=o in moving) for o in outs],
    )


def make_plan(objects, units_and_labels, kind="plan", name="test"):
    """``units_and_labels``: [(inputs, label, outputs[, roles])]; ids u1.., a1.. in order;
    ``roles`` maps role names to object ids (``{"part": "o1", "base": "o3"}``)."""
    actions, units = [], []
    for i, entry in enumerate(units_and_labels, 1):
        ins, label, outs, *rest = entry
        roles = rest[0] if rest else {}
        actions.append(ActionNode(id=f"a{i}", label=label, roles=roles))
        units.append(unit(f"u{i}", f"a{i}", ins, outs))
    return Plan(kind=kind, metadata={"name": name}, objects=objects, actions=actions, units=units)


def salad():
    """chop onion; chop tomato; mix both in a bowl (goal)."""
    objects = [
        obj("o1", "onion", "whole"),
        obj("o2", "knife"),
        obj("o3", "onion", "chopped"),
        obj("o4", "tomato", "whole"),
        obj("o5", "tomato", "chopped"),
        obj("o6", "bowl", "empty"),
        obj("o7", "bowl", contents=["onion", "tomato"], goal=True),
    ]
    return make_plan(
        objects,
        [
            (["o1", "o2"], "chop", ["o3", "o2"]),
            (["o4", "o2"], "chop", ["o5", "o2"]),
            (["o3", "o5", "o6"], "mix", ["o7"]),
        ],
    )


def one_unit_plan(label="bowl", state=None, action="stir", **action_fields) -> Plan:
    """One object ``label`` in ``state`` (default ``empty``) kept by one action ``action``
    (extra fields go to the action node)."""
    node = ObjectNode(id="o1", label=label, states=[state or State(label="empty")])
    return Plan(
        objects=[node],
        actions=[ActionNode(id="a1", label=action, **action_fields)],
        units=[unit("u1", "a1", ["o1"], ["o1"])],
    )

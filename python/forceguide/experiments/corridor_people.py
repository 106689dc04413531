"""The corridor's people: which person a run's ``person`` and ``pusher`` options mean, how each
is set up on a layout (the walker's goal, the sighted walker's path, the adversary's targets)
and what a summary records of it. The people themselves are in :mod:`forceguide.sim.people`
and :mod:`forceguide.sim.adversary`."""
from __future__ import annotations

from dataclasses import asdict, replace
from typing import Any

import numpy as np

from .corridor_layouts import CorridorLayout, sighted_path

__all__ = ["PERSONS", "person_params", "make_person", "describe_person"]

#: The corridor's people (the ``person`` option): "walker" :class:`~forceguide.sim.people.
#: WalkingPusher` (blindfolded, a spring-damper arm, pushes toward the far end in the world,
#: 8 s patience: the default), "blindfolded" :class:`~forceguide.sim.people.BlindfoldedPusher`
#: (the pusher before issue 12: straight ahead in the robot frame, 3 s patience), "sighted"
#: :class:`~forceguide.sim.people.SightedWalker` (walks the lattice's collision-free path).
PERSONS = ("walker", "blindfolded", "sighted", "adversarial")


def _params_classes():
    from forceguide.sim.adversary import AdversarialParams
    from forceguide.sim.people import BlindfoldedParams, SightedParams, WalkingPusherParams

    return {"walker": WalkingPusherParams, "blindfolded": BlindfoldedParams,
            "sighted": SightedParams, "adversarial": AdversarialParams}


def person_params(person: str | None = None, value: Any = None):
    """(kind, parameters) of the corridor's person from the ``person`` and ``pusher`` options.

    ``value`` is None (the defaults), a parameters object (its class names the kind:
    WalkingPusherParams, BlindfoldedParams, SightedParams), or a dict of fields of the kind's
    parameters (``person``; default "walker"). For compatibility with what the sweeps and the
    callers before issue 12 pass (``asdict(BlindfoldedParams(...))``, or {"force": 6.0}), a
    dict with no ``person`` whose fields are all BlindfoldedParams's and not all the walker's
    (e.g. it has ``force``) means "blindfolded". TypeError for an unknown field, ValueError for
    a bad value."""
    classes = _params_classes()
    if person is not None and person not in classes:
        raise ValueError(f"person must be one of {', '.join(PERSONS)}, got {person!r}")
    for kind, cls in classes.items():
        if type(value) is cls:
            if person is not None and person != kind:
                raise ValueError(f"pusher is a {cls.__name__}, which is the {kind!r} person's, "
                                 f"not the {person!r} person's")
            break
    else:
        if value is None:
            kind = person or "walker"
            value = classes[kind]()
        elif isinstance(value, dict):
            from dataclasses import fields as _fields

            legacy = {f.name for f in _fields(classes["blindfolded"])}
            walker = {f.name for f in _fields(classes["walker"])}
            keys = set(value)
            kind = person or ("blindfolded" if keys <= legacy and not keys <= walker else "walker")
            cls = classes[kind]
            known = {f.name for f in _fields(cls)}
            bad = sorted(set(value) - known)
            if bad:
                raise TypeError(f"the {kind} person ({cls.__name__}) has no parameter(s) {bad}; "
                                f"it has: {', '.join(sorted(known))}")
            value = replace(cls(), **value)
        else:
            raise TypeError(f"pusher must be a person's parameters (WalkingPusherParams, "
                            f"BlindfoldedParams, SightedParams), a dict of their fields or None, "
                            f"got {value!r}")
    if hasattr(value, "validate"):
        value.validate()
    return kind, value


def make_person(kind: str, params, layout: "CorridorLayout", spec, start_pose):
    """The person object and what the summary records about how it was set up."""
    from forceguide.sim.people import BlindfoldedPusher, SightedWalker, WalkingPusher

    if kind == "blindfolded":
        return BlindfoldedPusher(params), {}
    if kind == "walker":
        return WalkingPusher(params, goal=(layout.end_x, float(start_pose[1]))), {}
    if kind == "adversarial":  # shoves toward the boxes, then the walls (issue 13's stress)
        from forceguide.sim.adversary import AdversarialPusher

        targets = [b.center for b in layout.obstacle_boxes()]
        return AdversarialPusher(params, targets, walls_y=(-layout.width / 2, layout.width / 2)), {}
    path, how = sighted_path(layout, spec, start=start_pose)
    return SightedWalker(path, params), {"path_source": how,
                                         "path": np.round(path.points[::5], 4).tolist()}


def describe_person(kind: str, pusher, params) -> dict[str, Any]:
    if kind == "blindfolded":
        return {"kind": kind, "force": pusher.force, "gave_up_at": pusher.gave_up_at,
                "params": asdict(params)}
    return pusher.describe()

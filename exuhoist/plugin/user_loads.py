"""The loads a user adds by hand on the hoist's items, and what the static start makes of them.

An Exudyn user expects ``mbs.SolveStatic`` semantics: the start is the equilibrium under
everything added. ``add_hoist`` starts the hoisting ropes statically stretched under
M_C g + P + the user's conveyance loads (MODEL.md s.3: K_ff w_f = F_f - K_f0 e0 with the end
load on the conveyance dof); loads added after it are found here, at the solver start:
  * a ``LoadCoordinate`` on a conveyance's coordinate q_C (its Node1D, coordinate 0, positive
    down; a loadUserFunction is read at t = 0) is a load the start takes:
    ``plugin.solve_dynamic`` re-stretches the hoisting ropes under it
    (HoistItems.set_conveyance_loads), a plain ``mbs.SolveDynamic`` refuses to start without
    it (the start state is already in place when Exudyn calls the first load);
  * any other load on the hoist's nodes or bodies (a hoisting rope's w, the balance rope's
    nodes or torsion coordinate, a LoadMassProportional on a conveyance) is refused: the static
    start does not solve for it. ``LoadForceVector`` cannot act on a conveyance (its node is
    1-D): a force on a conveyance is a LoadCoordinate on its marker (``conveyance_left.marker``).
"""
from __future__ import annotations

import numpy as np

from ..errors import UserLoadError

__all__ = ["collect_conveyance_loads", "start_loads", "check_start_loads"]

_SIDES = ("left", "right")


def _load_value(mbs, load):
    """The static value [N] of a LoadCoordinate: its user function at t = 0, or its load."""
    uf = load.get("loadUserFunction")
    if isinstance(uf, dict) and uf.get("function") is not None:
        return float(uf["function"](mbs, 0.0, float(load.get("load", 0.0))))
    return float(load.get("load", 0.0))


def _where(items, node=None, body=None):
    """What of the hoist a node or body is (for messages)."""
    names = {}
    for k, side in enumerate(_SIDES):
        conv = (items.conveyance_left, items.conveyance_right)[k]
        names[("node", conv.node)] = f"{side} conveyance's coordinate q_C"
        names[("body", conv.object)] = f"{side} conveyance (ObjectMass1D)"
        for j, rope in enumerate(items.hoisting_ropes[k]):
            names[("node", rope.node)] = f"{side} hoisting rope {j}'s nodal w"
            names[("body", rope.object)] = f"{side} hoisting rope {j}"
    for j, bro in enumerate(items.balance_ropes):
        names[("node", bro.torsion_node)] = f"balance rope {j}'s torsion coordinate phi"
        for n in bro.cable.nodes:
            names[("node", n)] = f"balance rope {j}'s cable node {n}"
        for o in bro.cable.objects:
            names[("body", o)] = f"balance rope {j}'s cable element {o}"
    key = ("node", node) if node is not None else ("body", body)
    return names.get(key, f"item {key[1]} ({key[0]})")


def _marker_targets(marker):
    """(node numbers, body numbers) a marker dict refers to."""
    nodes, bodies = [], []
    for k, out in (("nodeNumber", nodes), ("nodeNumbers", nodes), ("bodyNumber", bodies),
                   ("bodyNumbers", bodies), ("objectNumber", bodies)):
        v = marker.get(k)
        if v is None:
            continue
        out.extend(int(x) for x in (v if isinstance(v, (list, tuple)) else [v]))
    return nodes, bodies


def collect_conveyance_loads(mbs, items):
    """The user's loads on the hoist of ``items`` (added outside add_hoist).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the hoist.
    items : HoistItems
        What add_hoist returned (its ``own_items`` ranges tell its own loads, nodes, bodies).

    Returns
    -------
    loads : ndarray (2,)
        The summed static LoadCoordinate [N] on the left / right conveyance's q_C (positive
        down).
    taken : list of str
        A description of each load taken (for messages).

    Raises
    ------
    UserLoadError
        When a load acts on an item of the hoist other than a conveyance coordinate, or on a
        conveyance in another form than a LoadCoordinate (module docstring).
    """
    (l0, n0, o0), (l1, n1, o1) = items.own_items
    conv_nodes = [int(items.conveyance_left.node), int(items.conveyance_right.node)]
    loads, taken, refused = np.zeros(2), [], []
    for i in range(int(mbs.systemData.NumberOfLoads())):
        if l0 <= i < l1:
            continue
        ld = mbs.GetLoad(i)
        nodes, bodies = _marker_targets(mbs.GetMarker(int(ld["markerNumber"])))
        mine_n = [n for n in nodes if n0 <= n < n1]
        mine_b = [b for b in bodies if o0 <= b < o1]
        if not mine_n and not mine_b:
            continue
        label = f"load {i} ('{ld.get('name', '')}', Load{ld['loadType']})"
        if ld["loadType"] == "Coordinate" and len(mine_n) == 1 and mine_n[0] in conv_nodes:
            k = conv_nodes.index(mine_n[0])
            value = _load_value(mbs, ld)
            loads[k] += value
            taken.append(f"{label}: {value:g} N on the {_SIDES[k]} conveyance's q_C")
            continue
        where = _where(items, node=mine_n[0]) if mine_n else _where(items, body=mine_b[0])
        refused.append(f"{label} acts on the {where}")
    if refused:
        raise UserLoadError(
            "the hoist's static start cannot take " + "; ".join(refused) + ". It takes loads on "
            "the conveyance coordinates only: a LoadCoordinate on items.conveyance_left.marker "
            "or items.conveyance_right.marker (positive down; LoadForceVector cannot act on a "
            "conveyance, its node is 1-D), or the static load your items put on each "
            "conveyance through add_hoist(conveyance_loads=(left, right)) [N]")
    return loads, taken


def start_loads(mbs, items):
    """The (2,) static conveyance loads [N] the start of ``items`` must include: the declared
    add_hoist(conveyance_loads=...) (the total of the user's items on each conveyance), or, when
    none were declared, the user's LoadCoordinates on the conveyance coordinates.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the hoist.
    items : HoistItems
        What add_hoist returned.

    Returns
    -------
    ndarray (2,)
        Left, right [N], positive down.

    Raises
    ------
    UserLoadError
        A load the start cannot take (collect_conveyance_loads), or a LoadCoordinate on a
        conveyance whose declared load is 0.
    """
    loads, taken = collect_conveyance_loads(mbs, items)
    declared = items.declared_loads
    if declared is None:
        return loads
    for k, side in enumerate(_SIDES):
        if loads[k] != 0.0 and declared[k] == 0.0:
            which = "; ".join(x for x in taken if f"the {side} conveyance" in x)
            raise UserLoadError(
                f"{which}, but add_hoist(conveyance_loads=...) declares 0 N on the {side} "
                f"conveyance: declare the total static load of your items on each conveyance "
                f"there, or leave conveyance_loads=None so that the start collects the "
                f"LoadCoordinates on the conveyance coordinates")
    return np.asarray(declared, float).copy()


def check_start_loads(mbs, items, t):
    """At a solver start at t = 0: UserLoadError unless the start state of ``items`` includes
    the user's loads (start_loads); called by the conveyances' first load evaluation, so that a
    plain ``mbs.SolveDynamic`` does not start out of equilibrium. Other start times continue
    from a state of their own and are not checked.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system holding the hoist.
    items : HoistItems
        What add_hoist returned.
    t : float
        The time of the load evaluation [s].

    Raises
    ------
    UserLoadError
        When the loads differ from those the start was stretched under.
    """
    if items.cache.get("loads_checked") or t != 0.0:
        return
    need = start_loads(mbs, items)
    have = items.conveyance_loads
    if not np.allclose(need, have, rtol=1e-12, atol=0.0):
        _, taken = collect_conveyance_loads(mbs, items)
        raise UserLoadError(
            f"the hoist starts in the static state under the conveyance loads {have.tolist()} "
            f"N (left, right), but the system carries {need.tolist()} N ({'; '.join(taken)}): "
            f"start with exuhoist.plugin.solve_dynamic(mbs, items, settings), which includes "
            f"them, or declare them in add_hoist(conveyance_loads=(left, right))")
    items.cache["loads_checked"] = True

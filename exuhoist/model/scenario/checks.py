"""The rules a scenario obeys: every field of its annotated type and in its range, the
fields consistent with each other and with the physics, a mesh that fits, a trip that can be
planned, and each rope of a set valid; every problem found is named in one ScenarioError."""
from __future__ import annotations

import math
import unicodedata
from dataclasses import fields

from ...errors import ScenarioError
from .coercion import _coerce
from .limits import (ATTACHMENT_OFFSET, LOWER_BOUNDS, MAX_BALANCE_ROPE_ELEMENTS, MAX_STEPS,
                     MIN_ELEMENT_LENGTH, UPPER_BOUNDS)
from .messages import _message, _short
from .sections import SECTIONS, get_type_hints, iter_fields


def _validate(sc) -> None:
    """Raise a ScenarioError naming the problems of the Scenario ``sc``: first the types
    (NumPy scalars are turned into Python numbers on the way), then every field's range,
    then the cross-field rules one group at a time (each group assumes the ones before)."""
    problems = _check_types(sc)      # also turns NumPy scalars into Python numbers
    if problems:
        raise ScenarioError(_message(problems))
    for path, value, f, _ in iter_fields(sc):
        problems += _check_field(path, value, f)
    if problems:
        raise ScenarioError(_message(problems))
    problems = _check_consistency(sc)
    if not problems:
        problems = _check_mesh_size(sc)
    if not problems:
        problems = _check_trip_profile(sc)
    if not problems:
        problems = _check_rope_set(sc)
    if not problems:
        problems = _check_hoisting_rope_set(sc)
    if problems:
        raise ScenarioError(_message(problems))


def _check_types(sc) -> list[str]:
    """Every field of a directly constructed Scenario has its annotated type (the sections are
    the section classes); NumPy scalars and lists are turned into the plain values to_toml
    writes (the frozen dataclasses are updated in place)."""
    problems = []
    for f in fields(sc):
        value = getattr(sc, f.name)
        if f.name in SECTIONS:
            cls = SECTIONS[f.name]
            if not isinstance(value, cls):
                problems.append(f"{f.name} = {_short(value)}: expected a {cls.__name__} section "
                                f"(exuhoist.model.scenario.{cls.__name__}); in a dict or TOML file: "
                                f"a table")
                continue
            hints = get_type_hints(cls)
            for g in fields(value):
                v = getattr(value, g.name)
                n = len(problems)
                c = _coerce(f"{f.name}.{g.name}", v, hints[g.name], problems)
                if len(problems) == n and c is not v:
                    object.__setattr__(value, g.name, c)
        else:
            n = len(problems)
            c = _coerce(f.name, value, get_type_hints(type(sc))[f.name], problems)
            if len(problems) == n and c is not value:
                object.__setattr__(sc, f.name, c)
    return problems


#: Unicode categories a name may not hold: control and format characters (a right-to-left
#: override U+202E reverses the terminal line it is printed on), unpaired surrogates, line and
#: paragraph separators
_NAME_REFUSED = ("Cc", "Cf", "Cs", "Zl", "Zp")


def _check_name(value) -> list[str]:
    """The scenario name is a one-line label (printed in messages, figure titles, run folders):
    no control or format characters, line or paragraph separators or unpaired surrogates; 200
    characters at most."""
    bad = [ch for ch in value if unicodedata.category(ch) in _NAME_REFUSED]
    if bad:
        kind = "format" if unicodedata.category(bad[0]) == "Cf" else "control"
        label = unicodedata.name(bad[0], "")
        return [f"name = {_short(value)}: contains the {kind} character U+{ord(bad[0]):04X}"
                + (f" ({label})" if label else "") + "; a name is a one-line label"]
    if len(value) > 200:
        return [f"name: {len(value)} characters; a name is a label of at most 200"]
    return []


def _check_field(path, value, f) -> list[str]:
    md = f.metadata
    if not md:
        return []
    if path == "name":
        return _check_name(value)
    out = []
    if path == "solver.t_end":
        if value == "trip":
            return []
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
                or not math.isfinite(value):
            return [f"{path} = {value!r}: expected a positive number of seconds or \"trip\""]
        return []
    vals = value if isinstance(value, tuple) else (value,)
    for v in vals:
        if isinstance(v, float) and not math.isfinite(v):
            out.append(f"{path} = {value!r}: must be finite")
            return out
    if md.get("choices") and value not in md["choices"]:
        out.append(f"{path} = {value!r}: allowed values are {', '.join(map(repr, md['choices']))}")
    for v in vals:
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        if md.get("min_open") is not None and not v > md["min_open"]:
            out.append(f"{path} = {value!r}: must be positive ({md['doc'] or path}, in {md['unit']})")
            break
        if md.get("min") is not None and not v >= md["min"]:
            out.append(f"{path} = {value!r}: must not be negative ({md['doc'] or path}, in {md['unit']})")
            break
        unit = "" if md["unit"] == "-" else " " + md["unit"]
        if path in UPPER_BOUNDS and not v <= UPPER_BOUNDS[path][0]:
            top, why = UPPER_BOUNDS[path]
            out.append(f"{path} = {_short(value)}: at most {top:g}{unit} ({why})")
            break
        if path in LOWER_BOUNDS and not v >= LOWER_BOUNDS[path][0]:
            bottom, why = LOWER_BOUNDS[path]
            out.append(f"{path} = {_short(value)}: unphysically small, at least {bottom:g}{unit} "
                       f"({why})")
            break
    return out


def _check_consistency(sc) -> list[str]:
    """Cross-field rules: trip vs rope lengths, rope reaching the attachments, the mesh."""
    out = _check_physics(sc)
    tr, geo, br, mesh = sc.trip, sc.geometry, sc.balance_rope, sc.mesh
    if tr.travel > tr.l_left_0 - tr.l_min + 1e-9:
        out.append(f"trip.travel = {tr.travel!r}: longer than the left rope allows (l_left_0 - l_min "
                   f"= {tr.l_left_0 - tr.l_min:g} m): the conveyance would hit the sheave")
    out += _check_steps(sc.solver, sc.solver.t_end)
    n_per = sc.output.interval / sc.solver.h
    if not math.isfinite(n_per) or abs(n_per - round(n_per)) > 1e-9 * max(1.0, n_per) \
            or round(n_per) < 1:
        out.append(f"output.interval = {sc.output.interval!r}: not a whole number of time steps "
                   f"(solver.h = {sc.solver.h!r} s); outputs lie on steps")
    if sc.solver.rho_inf > 1.0:
        out.append(f"solver.rho_inf = {sc.solver.rho_inf!r}: must be in [0, 1]")
    # the attachments are furthest apart at the end of the trip or at its start
    d0 = math.hypot(geo.S_c, geo.H)
    d1 = math.hypot(geo.S_c, geo.H - 2.0 * tr.travel)
    need = max(d0, d1)
    if br.length <= need:
        out.append(f"balance_rope.length = {br.length!r}: too short to reach both attachments "
                   f"(they are up to {need:g} m apart over the trip)")
    if br.count > 1 and not br.spacing > sc.contact.diameter:
        out.append(f"balance_rope.spacing = {br.spacing!r}: at most contact.diameter = "
                   f"{sc.contact.diameter:g} m, so {br.count} ropes (balance_rope.count) would "
                   f"overlap at their attachments; the spacing must exceed the rope diameter")
    if sc.output.observation_depth >= (br.length - geo.H) / 2.0 and br.length > need:
        out.append(f"output.observation_depth = {sc.output.observation_depth!r}: below the loop "
                   f"(the loop hangs about {(br.length - geo.H) / 2:g} m below the left attachment)")
    if len(mesh.part_lengths) != 9 or len(mesh.element_lengths) != 9:
        out.append(f"mesh.part_lengths / mesh.element_lengths: need 9 values each (parts I..IX), got "
                   f"{len(mesh.part_lengths)} and {len(mesh.element_lengths)}")
        return out
    if any(x <= 0 for x in mesh.element_lengths):
        out.append(f"mesh.element_lengths = {list(mesh.element_lengths)}: must all be positive")
    if mesh.mode == "explicit":
        if any(x <= 0 for x in mesh.part_lengths):
            out.append(f"mesh.part_lengths = {list(mesh.part_lengths)}: must all be positive")
        total = sum(mesh.part_lengths)
        if abs(total - br.length) > 1e-9 * br.length:
            out.append(f"mesh.part_lengths add up to {total:.10g} m, but balance_rope.length = "
                       f"{br.length!r} m: make them agree (or use mesh.mode = \"auto\")")
        elif br.length > need:
            s_loop = (br.length - geo.H) / 2.0
            a = sum(mesh.part_lengths[:4])
            b = a + mesh.part_lengths[4]
            if not a <= s_loop <= b:
                out.append(f"mesh.part_lengths: the fine part V spans s = {a:g}..{b:g} m but the loop's "
                           f"lowest point is near s = {s_loop:g} m: move it (or use mesh.mode = \"auto\")")
    else:
        if any(x <= 0 for x in mesh.part_lengths[1:8]):
            out.append(f"mesh.part_lengths = {list(mesh.part_lengths)}: parts II-VIII must be positive")
        elif br.length > need:
            s_loop = (br.length - geo.H) / 2.0
            first = s_loop - mesh.part_lengths[4] / 2 - sum(mesh.part_lengths[1:4])
            last = br.length - first - sum(mesh.part_lengths[1:8])
            if first <= 0 or last <= 0:
                out.append(f"mesh (auto): parts II-VIII ({sum(mesh.part_lengths[1:8]):g} m) do not fit "
                           f"around the loop at s = {s_loop:g} m on a {br.length:g} m rope: shorten them")
    return out


def _check_physics(sc) -> list[str]:
    """Cross-field physical limits: a positive definite section stiffness, a rope that can be
    pulled but not pushed, a moving rope slower than its waves, a consistent geometry."""
    out = []
    br, tr, geo, hr, sh = sc.balance_rope, sc.trip, sc.geometry, sc.hoisting_ropes, sc.sheave
    # MODEL.md s.4: W = 1/2 [Q_a eps^2 + (Q_b + Q_c) eps tau + Q_d tau^2] (+ EI kappa^2); the
    # (eps, tau) block [[Q_a, c], [c, Q_d]] with c = (Q_b + Q_c)/2 is positive definite iff
    # Q_a > 0, Q_d > 0 (field checks) and c^2 < Q_a Q_d. (Q_b Q_c < Q_a Q_d, the determinant
    # of the unsymmetrised matrix, is weaker: c^2 >= Q_b Q_c.)
    if br.Q_b * br.Q_c < 0:
        out.append(f"balance_rope.Q_b = {br.Q_b!r}, balance_rope.Q_c = {br.Q_c!r}: the two "
                   f"couplings must have the same sign (an elastic section's coupling is "
                   f"reciprocal, Q_b ~ Q_c; both negative describe the opposite lay direction)")
    c = 0.5 * (br.Q_b + br.Q_c)
    if not c * c < br.Q_a * br.Q_d:
        out.append(f"balance_rope.Q_b, Q_c = {br.Q_b!r}, {br.Q_c!r}: ((Q_b + Q_c)/2)^2 = {c * c:.4g} "
                   f"must be below Q_a Q_d = {br.Q_a * br.Q_d:.4g} N^2 m^2, else the section "
                   f"stiffness [[Q_a, (Q_b+Q_c)/2], [(Q_b+Q_c)/2, Q_d]] is not positive definite "
                   f"(some stretch-twist combination would release energy)")
    if br.J_m > br.rho * 1.0:
        out.append(f"balance_rope.J_m = {br.J_m!r}: at most rho x 1 m^2 = {br.rho:g} kg m (the "
                   f"section's radius of gyration would exceed 1 m; a 40 mm rope: rho d^2/16)")
    if sh.A0 > 0.1 * sh.R:
        out.append(f"sheave.A0 = {sh.A0!r}: at most a tenth of the sheave radius ({0.1 * sh.R:g} m): "
                   f"the excitation is a small run-out of the worn groove")
    if not tr.a_max < sc.g:
        out.append(f"trip.a_max = {tr.a_max!r}: must be below g = {sc.g:g} m/s^2, or the ropes "
                   f"would have to push the decelerating conveyance (a rope only pulls)")
    for side, Qa, rho in (("left", hr.Q_a_left, hr.rho_left), ("right", hr.Q_a_right, hr.rho_right)):
        c_wave = math.sqrt(Qa / rho)
        if not tr.v_max < c_wave:
            out.append(f"trip.v_max = {tr.v_max!r}: must be below the {side} hoisting rope's "
                       f"longitudinal wave speed sqrt(Q_a/rho) = {c_wave:.4g} m/s (the moving-rope "
                       f"equations of MODEL.md s.3 change type at that speed)")
    # MODEL.md s.1: the attachments hang below the conveyances, which hang l_left_0 and
    # l_right_0 below the sheave: H = l_left_0 - l_right_0 + (difference of the attachments'
    # depths below the rope ends), which a conveyance's height bounds
    dH = geo.H - (tr.l_left_0 - tr.l_right_0)
    if abs(dH) > ATTACHMENT_OFFSET:
        out.append(f"geometry.H = {geo.H!r}: the hoisting ropes (trip.l_left_0 = {tr.l_left_0:g} m, "
                   f"trip.l_right_0 = {tr.l_right_0:g} m) put the right attachment "
                   f"{tr.l_left_0 - tr.l_right_0:g} m above the left one; H may differ from that "
                   f"by at most {ATTACHMENT_OFFSET:g} m (the attachments' depths below the two "
                   f"conveyances; the paper: 0.8 m)")
    neg = [t for t in sc.output.configuration_times if t < 0]
    if neg:
        out.append(f"output.configuration_times = {list(sc.output.configuration_times)}: times "
                   f"before the start of the trip (t < 0)")
    return out


def _check_mesh_size(sc) -> list[str]:
    """Element lengths the slender-beam element can represent, and a mesh that fits in memory
    (counted before anything is allocated)."""
    short = [x for x in sc.mesh.element_lengths if x < MIN_ELEMENT_LENGTH]
    if short:
        return [f"mesh.element_lengths = {list(sc.mesh.element_lengths)}: each at least "
                f"{MIN_ELEMENT_LENGTH:g} m (the ANCF cable is a slender-beam element; 1 mm is a "
                f"fortieth of the paper rope's diameter)"]
    from ..mesh import part_element_counts
    n = sum(part_element_counts(sc)) * sc.balance_rope.count
    if n > MAX_BALANCE_ROPE_ELEMENTS:
        ropes = (f" ({sc.balance_rope.count} ropes, balance_rope.count)"
                 if sc.balance_rope.count > 1 else "")
        return [f"mesh.element_lengths = {list(sc.mesh.element_lengths)}: {n} balance-rope{ropes} "
                f"elements, at most {MAX_BALANCE_ROPE_ELEMENTS} (about 0.1-0.2 MB of memory each "
                f"in a run; the uniform 0.2 m mesh of the paper rope has 4832)"]
    return []


def _check_steps(sv, t_end) -> list[str]:
    """At most MAX_STEPS time steps of h to t_end [s] ("trip": not known here)."""
    if t_end == "trip":
        return []
    steps = float(t_end) / sv.h
    if not steps <= MAX_STEPS:
        return [f"solver.h = {sv.h!r}: {steps:.3g} time steps to t = {float(t_end):g} s, at most "
                f"{MAX_STEPS:.3g} (at milliseconds per step, more than a day of computation): "
                f"use a longer solver.h or a shorter solver.t_end"]
    return []


def _check_trip_profile(sc) -> list[str]:
    """Trip rules that need the planned profile (exuhoist/model/trip.py check_trip), and the
    step count of a run over the whole trip (solver.t_end = "trip"; a table's is checked when
    the table is read)."""
    from ..trip import check_trip, trip_duration
    out = check_trip(sc.trip)
    if not out and sc.solver.t_end == "trip" and sc.trip.profile != "table":
        out = _check_steps(sc.solver, trip_duration(sc.trip))
    return out


def _check_rope_set(sc) -> list[str]:
    """A set of balance ropes with per-rope overrides: one table per rope, and each rope's own
    single-rope scenario valid (its length reaches the attachments, its mesh fits it)."""
    br = sc.balance_rope
    if not br.ropes:
        return []
    if len(br.ropes) != br.count:
        return [f"balance_rope.ropes: {len(br.ropes)} tables but balance_rope.count = "
                f"{br.count}: give one per rope (or none)"]
    from ..rope_set import rope_scenario
    out = []
    for k in range(br.count):
        try:
            rope_scenario(sc, k)
        except ScenarioError as exc:
            why = str(exc).removeprefix("invalid scenario: ")
            out.append(f"balance_rope.ropes[{k}]: rope {k} on its own is not a valid scenario: "
                       f"{why}")
    return out


def _check_hoisting_rope_set(sc) -> list[str]:
    """Several hoisting ropes per side: one override table per rope, overrides only without
    tension balancing, every rope long and taut over the trip (hoisting_rope_set.py)."""
    hr = sc.hoisting_ropes
    if hr.ropes and len(hr.ropes) != hr.count:
        return [f"hoisting_ropes.ropes: {len(hr.ropes)} tables but hoisting_ropes.count = "
                f"{hr.count}: give one per rope (or none)"]
    if hr.ropes and hr.tension_balancing:
        return ["hoisting_ropes.ropes: per-rope overrides need hoisting_ropes.tension_balancing "
                "= false (with balancing the ropes share the load equally: one equivalent rope)"]
    if hr.tension_balancing:
        return []
    from ..hoisting_rope_set import check_rope_set
    return check_rope_set(sc)

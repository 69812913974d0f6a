"""Reading a JSBSim aircraft's own XML files and writing its bare-airframe copy.

The control channels are found from the properties the aerodynamic tables read: each record
control (``de``, ``da``, ``dr``) drives every surface property of :data:`CHANNEL_BASES` the tables
read (elevator or stabilator, ailerons or flaperons, rudder; ruddervators take part in both ``de``
and ``dr``), in its ``-rad``, ``-deg`` or ``-norm`` form. A property the tables read that the
aircraft's flight controls compute from those surfaces alone through gains and sums (a mechanical
linkage, such as the C172X's ``fcs/effective-aileron-pos``) keeps its linkage; every other control
property the tables read is held fixed.
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import jsbsim

from sid.errors import ConfigError

FT = 0.3048
"""m per ft."""
SLUG = 14.59390294
"""kg per slug."""
SLUG_FT2 = SLUG * FT**2
"""kg m^2 per slug ft^2."""
LBF = 4.4482216152605
"""N per lbf."""
SLUG_FT3 = SLUG / FT**3
"""kg/m^3 per slug/ft^3."""
LB = 0.45359237
"""kg per lb (mass)."""

CHANNELS = ("de", "da", "dr")

CHANNEL_BASES: Mapping[str, Mapping[str, float]] = {
    "fcs/elevator-pos": {"de": 1.0},
    "fcs/stabilator-pos": {"de": 1.0},
    "fcs/left-stabilator-pos": {"de": 1.0},
    "fcs/right-stabilator-pos": {"de": 1.0},
    "fcs/left-aileron-pos": {"da": 1.0},
    "fcs/right-aileron-pos": {"da": -1.0},
    "fcs/aileron-pos": {"da": 1.0},
    "fcs/flaperon-pos": {"da": 1.0},
    "fcs/left-flaperon-pos": {"da": 1.0},
    "fcs/right-flaperon-pos": {"da": -1.0},
    "fcs/rudder-pos": {"dr": 1.0},
    "fcs/left-ruddervator-pos": {"de": 1.0, "dr": 1.0},
    "fcs/right-ruddervator-pos": {"de": 1.0, "dr": -1.0},
}
"""Surface property (without its ``-rad``/``-deg``/``-norm`` ending) -> the factor from each
control's deflection (rad, JSBSim's sign) to the surface's own. JSBSim's convention moves
the right aileron (flaperon) opposite to the left one; a ruddervator moves with the elevator and,
differentially, with the rudder."""

_UNIT_FACTOR = {"-rad": 1.0, "-deg": 180.0 / math.pi, "-norm": 1.0}
_PROPERTY_NAME = re.compile(r"[A-Za-z_][\w.\-]*(\[\d+\])?(/[A-Za-z_][\w.\-]*(\[\d+\])?)+")
_LINKAGE_TAGS = ("summer", "pure_gain")  # static gearing only: no actuator, lag or schedule


@dataclasses.dataclass(frozen=True)
class SurfaceWrite:
    """One property the bare airframe writes from the record's controls.

    Attributes
    ----------
    prop : the JSBSim property (``fcs/elevator-pos-rad``).
    mix : control -> factor from its deflection (rad, JSBSim sign) to this property's
        surface deflection (rad).
    norm : written normalised: the deflection divided by the surface's largest one of its sign.
    limits : (min, max) deflection of the surface, rad, from the aircraft's flight controls.
    """

    prop: str
    mix: Mapping[str, float]
    norm: bool
    limits: tuple[float, float]

    def value(self, jsb: Mapping[str, float]) -> float:
        """The value to write for the record's deflections ``jsb`` (rad, JSBSim signs)."""
        rad = sum(gain * jsb[ch] for ch, gain in self.mix.items())
        if self.norm:
            return rad / (self.limits[1] if rad >= 0.0 else -self.limits[0])
        return rad * _UNIT_FACTOR[self.prop[self.prop.rfind("-"):]]


@dataclasses.dataclass(frozen=True)
class Airframe:
    """What the bare airframe of one JSBSim aircraft is made of, read from its files.

    Attributes
    ----------
    name : the aircraft's folder name.
    writes : the surface properties the record's controls drive.
    channel_limits : control -> (min, max) deflection, rad, JSBSim sign.
    held : control properties the tables read that are held fixed (value 0).
    declared : the properties the bare flight-control section declares.
    linkage : names of the flight-control components kept as a mechanical linkage.
    dropped_systems : positions of the ``<system>`` sections removed (they drive surfaces).
    throttle_max : largest throttle (2 with a JSBSim afterburner on throttle 1..2).
    piston : an engine is a JSBSim piston engine, whose mixture is leaned with altitude.
    blade_angles : per engine, the blade angle (deg) its variable-pitch propeller is held at (the
        middle of its pitch range; the governor is a loop, opened like the flight controls), or
        None (fixed pitch, no propeller).
    turboprop : an engine is a JSBSim turboprop, which sets its N1 to idle on the first step after
        an initial condition unless its steady state is found again (``FGTurboProp``).
    alpha_range, beta_range : (min, max) rad of the aerodynamic tables (:func:`table_range`).
    """

    name: str
    writes: tuple[SurfaceWrite, ...]
    channel_limits: Mapping[str, tuple[float, float]]
    held: Mapping[str, float]
    declared: frozenset[str]
    linkage: tuple[str, ...]
    dropped_systems: frozenset[int]
    throttle_max: float
    piston: bool
    blade_angles: tuple[float | None, ...]
    turboprop: bool
    alpha_range: tuple[float, float]
    beta_range: tuple[float, float]

    def surface_props(self, ch: str) -> list[str]:
        return [w.prop for w in self.writes if w.mix.get(ch)]


def installed_aircraft() -> list[str]:
    """Names of the aircraft shipped with the installed JSBSim package (``f16``, ``c172p`` ...)."""
    folder = os.path.join(jsbsim.get_default_root_dir(), "aircraft")
    return sorted(
        name for name in os.listdir(folder) if os.path.isfile(os.path.join(folder, name, f"{name}.xml"))
    )


def aircraft_folder(aircraft: str) -> str:
    return os.path.join(jsbsim.get_default_root_dir(), "aircraft", aircraft)


def read_airframe(aircraft: str) -> Airframe:
    """The bare airframe of an installed aircraft; a :class:`ConfigError` says why one cannot be made."""
    root = jsbsim.get_default_root_dir()
    source = aircraft_folder(aircraft)
    config = ET.parse(os.path.join(source, f"{aircraft}.xml")).getroot()
    propulsion = config.find("propulsion")
    if propulsion is None or propulsion.find("engine") is None:
        raise ConfigError(
            f"JSBSim aircraft '{aircraft}' has no engine: sidplan trims steady level flight with the throttle, "
            "which a glider or a ballistic body cannot hold"
        )
    # JSBSim looks for engine files in the aircraft's Engines folder, then in its engine path.
    folders = (os.path.join(source, "Engines"), os.path.join(root, "engine"))
    engines = _engine_specs(config, folders)
    aero = _section(config, "aerodynamics", source)
    read = _fcs_properties_read(aero)
    systems = _systems(config, source, os.path.join(root, "systems"))
    controls = [_section(config, "flight_control", source), _section(config, "autopilot", source), *systems.values()]
    limits: dict[str, tuple[float, float]] = {}
    for section in controls:
        for prop, (lo, hi) in _surface_limits(section).items():
            old = limits.get(prop, (-math.inf, math.inf))
            limits[prop] = (max(old[0], lo), min(old[1], hi))
    linkage, leaves = _linkages(controls[0], read)
    writes, channel_limits = _surface_writes(aircraft, read | leaves, limits)
    written = {w.prop for w in writes}
    kept = set(linkage)
    # JSBSim derives |deflection| itself from the standard surfaces.
    derived = {f"fcs/mag-{base[4:]}-rad" for base in CHANNEL_BASES}
    held = {prop: 0.0 for prop in sorted(read - written - derived - kept)}
    # Systems that drive a surface or a held property are flight controls by another name.
    dropped = frozenset(
        index for index, section in systems.items() if _outputs(section) & (written | set(held) | kept)
    )
    # What the removed sections computed stays declared (at 0): the engines and the remaining
    # systems may read it, and JSBSim aborts on a missing property.
    removed = [*controls[:2], *(systems[i] for i in dropped)]
    remaining = set().union(set(), *(_outputs(section) for i, section in systems.items() if i not in dropped))
    orphans = {
        prop for prop in set().union(set(), *(_outputs(section) for section in removed)) - remaining - kept
        if _PROPERTY_NAME.fullmatch(prop)  # a component named in words is no property
    }
    # Systems written for FlightGear read what its GUI sets: its absolute properties (/sim/...) and
    # system properties no section computes (the F-104's radar range). They stay declared, at 0.
    words = {
        w.lstrip("-") for i, section in systems.items() if i not in dropped
        for el in section.iter() if el.text for w in el.text.split()
    }
    external = {w for w in words if w.startswith("/") and _PROPERTY_NAME.fullmatch(w[1:])}
    external |= {w for w in words if w.startswith("systems/") and _PROPERTY_NAME.fullmatch(w)} - remaining
    return Airframe(
        name=aircraft, writes=tuple(writes), channel_limits=channel_limits, held=held,
        declared=frozenset((read | written | orphans | external) - kept), linkage=tuple(linkage),
        dropped_systems=dropped, throttle_max=_throttle_max(engines),
        piston=any(spec.tag == "piston_engine" for spec in engines),
        blade_angles=tuple(_held_blade(spec) for spec in _thruster_specs(config, folders)),
        turboprop=any(spec.tag == "turboprop_engine" for spec in engines),
        alpha_range=table_range(aero, "alpha", (-math.pi / 2, math.pi / 2)),
        beta_range=table_range(aero, "beta", (-math.pi / 2, math.pi / 2)),
    )


def _section(config: ET.Element, tag: str, folder: str) -> ET.Element:
    """A top-level section of an aircraft file, following its ``file=`` reference if it has one."""
    element = config.find(tag)
    if element is None:
        return ET.Element(tag)
    ref = element.get("file")
    if ref:
        path = os.path.join(folder, ref if ref.endswith(".xml") else f"{ref}.xml")
        return ET.parse(path).getroot() if os.path.isfile(path) else ET.Element(tag)
    return element


def _fcs_properties_read(aero: ET.Element) -> set[str]:
    """``fcs/`` properties the aerodynamics read (surface positions and the like)."""
    found = set()
    for el in aero.iter():
        if el.tag in ("property", "independentVar") and el.text:
            name = el.text.strip().lstrip("-")
            if name.startswith("fcs/"):
                found.add(name)
    return found


def _systems(config: ET.Element, folder: str, systems_dir: str) -> dict[int, ET.Element]:
    """The aircraft's ``<system>`` sections by position among them, read from their files where referenced."""
    found = {}
    for index, element in enumerate(config.findall("system")):
        ref = element.get("file")
        if not ref:
            found[index] = element
            continue
        name = ref if ref.endswith(".xml") else f"{ref}.xml"
        # JSBSim looks in the aircraft's Systems folder, the aircraft folder, then its systems path.
        for path in (os.path.join(folder, "Systems", name), os.path.join(folder, name), os.path.join(systems_dir, name)):
            if os.path.isfile(path):
                found[index] = ET.parse(path).getroot()
                break
    return found


def _outputs(section: ET.Element) -> set[str]:
    """Properties the components of a flight-control or system section write."""
    written = set()
    for component in section.iter():
        written.update(el.text.strip() for el in component.findall("output") if el.text)
        if component.tag not in ("channel", "system", "flight_control", "autopilot") and component.get("name"):
            written.add(component.get("name").strip())
    return written


def _surface_base(prop: str) -> tuple[str, str] | None:
    """(base, unit ending) of a standard surface property, None for any other."""
    for ending in _UNIT_FACTOR:
        if prop.endswith(ending) and prop[: -len(ending)] in CHANNEL_BASES:
            return prop[: -len(ending)], ending
    return None


def _linkages(fcs: ET.Element, read: set[str]) -> tuple[list[str], set[str]]:
    """The flight-control components (by name, in file order) that compute a property the tables
    read from standard surface positions through gains and sums alone, and those surface properties."""
    components = {}
    for component in fcs.iter():
        if component.tag in _LINKAGE_TAGS and component.get("name"):
            components[component.get("name").strip()] = component
    order = list(components)
    kept: set[str] = set()
    leaves: set[str] = set()

    def resolve(prop: str, seen: frozenset[str]) -> set[str] | None:
        """Surface leaves of ``prop``, None when it is not a pure linkage of them."""
        if _surface_base(prop):
            return {prop}
        component = components.get(prop)
        if component is None or prop in seen or component.find("clipto") is not None:
            return None
        found: set[str] = set()
        for el in component.findall("input"):
            sub = resolve((el.text or "").strip().lstrip("-"), seen | {prop})
            if sub is None:
                return None
            found |= sub
        return found or None

    for prop in sorted(read):
        if _surface_base(prop) or prop not in components:
            continue
        found = resolve(prop, frozenset())
        if found:
            leaves |= found
            stack = [prop]
            while stack:
                name = stack.pop()
                if name in components and name not in kept:
                    kept.add(name)
                    stack.extend((el.text or "").strip().lstrip("-") for el in components[name].findall("input"))
    return [name for name in order if name in kept], leaves


def _surface_limits(fcs: ET.Element) -> dict[str, tuple[float, float]]:
    """Deflection ranges (rad, JSBSim sign) the aircraft's own flight-control system gives its ``-rad`` outputs."""
    limits: dict[str, tuple[float, float]] = {}
    for component in fcs.iter():
        targets = [el.text.strip() for el in component.findall("output") if el.text]
        if component.get("name"):
            targets.append(component.get("name").strip())
        targets = [t for t in targets if t.endswith("-rad")]
        scaled = component.tag == "aerosurface_scale"
        bounds = component.find("range") if scaled else component.find("clipto")
        if not targets or bounds is None:
            continue
        try:
            lo, hi = float(bounds.findtext("min")), float(bounds.findtext("max"))
            # an aerosurface_scale's gain multiplies its range (degrees to radians, often)
            gain = float(component.findtext("gain", "1")) if scaled else 1.0
        except (TypeError, ValueError):
            continue  # a range given by properties is not a fixed limit
        lo, hi = sorted((gain * lo, gain * hi))
        for target in targets:
            old = limits.get(target, (-math.inf, math.inf))
            limits[target] = (max(old[0], lo), min(old[1], hi))
    return limits


def _surface_writes(
    aircraft: str, used: set[str], limits: Mapping[str, tuple[float, float]]
) -> tuple[list[SurfaceWrite], dict[str, tuple[float, float]]]:
    """The properties the controls write, and each control's deflection range (rad, JSBSim sign)."""
    writes = []
    channel_limits = {ch: (-math.inf, math.inf) for ch in CHANNELS}
    for base, mix in CHANNEL_BASES.items():
        own = limits.get(f"{base}-rad", (-math.inf, math.inf))
        for ending in _UNIT_FACTOR:
            if f"{base}{ending}" not in used:
                continue
            if ending == "-norm" and not (math.isfinite(own[0]) and math.isfinite(own[1])):
                raise ConfigError(
                    f"JSBSim aircraft '{aircraft}': its tables read {base}-norm but its flight-control system "
                    "gives that surface no fixed deflection range to convert from radians"
                )
            writes.append(SurfaceWrite(f"{base}{ending}", dict(mix), ending == "-norm", own))
            for ch, gain in mix.items():
                lo, hi = sorted((own[0] / gain, own[1] / gain))
                old = channel_limits[ch]
                channel_limits[ch] = (max(old[0], lo), min(old[1], hi))
    for ch in CHANNELS:
        if not any(ch in w.mix for w in writes):
            looked = ", ".join(f"{b}-rad" for b, mix in CHANNEL_BASES.items() if ch in mix)
            raise ConfigError(
                f"JSBSim aircraft '{aircraft}' cannot be flown as a bare airframe: its aerodynamic tables read "
                f"no {ch} surface property (looked for {looked}, and -deg or -norm), so the {ch} channel would "
                "move nothing"
            )
    return writes, channel_limits


def _engine_specs(config: ET.Element, folders: tuple[str, ...]) -> list[ET.Element]:
    """The engine files of the aircraft's engines, looked for in ``folders`` in turn."""
    specs = []
    for engine in config.findall("propulsion/engine"):
        paths = [os.path.join(folder, f"{engine.get('file', '')}.xml") for folder in folders]
        found = next((p for p in paths if os.path.isfile(p)), None)
        if found:
            specs.append(ET.parse(found).getroot())
    return specs


def _thruster_specs(config: ET.Element, folders: tuple[str, ...]) -> list[ET.Element]:
    """Each engine's thruster file (an empty element where none is found), in engine order."""
    specs = []
    for engine in config.findall("propulsion/engine"):
        ref = engine.find("thruster")
        paths = [os.path.join(folder, f"{'' if ref is None else ref.get('file', '')}.xml") for folder in folders]
        found = next((p for p in paths if os.path.isfile(p)), None)
        specs.append(ET.parse(found).getroot() if found else ET.Element("none"))
    return specs


def _held_blade(spec: ET.Element) -> float | None:
    """Middle of a variable-pitch propeller's pitch range, deg; None for any other thruster."""
    try:
        low, high = float(spec.findtext("minpitch")), float(spec.findtext("maxpitch"))
    except (TypeError, ValueError):
        return None
    return 0.5 * (low + high) if spec.tag == "propeller" and low != high else None


def _throttle_max(specs: list[ET.Element]) -> float:
    """Largest throttle setting: 2 for turbines whose afterburner takes throttle 1..2 (JSBSim ``augmethod`` 2), else 1."""
    for spec in specs:
        if spec.findtext("augmented", "0").strip() == "1" and spec.findtext("augmethod", "0").strip() == "2":
            return 2.0
    return 1.0


def _table_points(table: ET.Element, angle: str) -> list[float] | None:
    """The breakpoints (rad) a table has in ``aero/<angle>-rad`` or ``-deg``, None when it has none."""
    variables = table.findall("independentVar")
    data = table.findall("tableData")
    if not data or not data[0].text:
        return None
    rows = [line.split() for line in data[0].text.strip().splitlines() if line.strip()]
    for var in variables:
        name = (var.text or "").strip()
        if name not in (f"aero/{angle}-rad", f"aero/{angle}-deg"):
            continue
        lookup = var.get("lookup", "row")
        try:
            if lookup == "table":
                points = [float(d.get("breakPoint")) for d in data]
            elif lookup == "column":
                points = [float(v) for v in rows[0]]
            elif any(v.get("lookup") == "column" for v in variables):
                points = [float(r[0]) for r in rows[1:]]
            else:
                points = [float(r[0]) for r in rows]
        except (TypeError, ValueError, IndexError):
            return None
        return [math.radians(p) for p in points] if name.endswith("-deg") else points
    return None


def table_range(aero: ET.Element, angle: str, default: tuple[float, float]) -> tuple[float, float]:
    """The span of ``aero/<angle>-rad`` (or ``-deg``) in which the aerodynamic tables hold data, rad.

    Every table counts. Within an axis (drag, side, lift, roll, pitch, yaw) the widest span any of
    its tables gives is where the axis is known; its narrower tables are increments JSBSim holds at
    their end values. Across the axes the narrowest span counts, as the aircraft is known only where
    all of them are; a table outside the axes (a function they call) counts as an axis of its own.
    A table of two breakpoints is a straight line its author let JSBSim hold past its ends (the
    C172's side force due to roll rate, 0..5.4 deg), not the edge of the data, and does not count.
    """
    in_axes = {id(t) for axis in aero.iter("axis") for t in axis.iter("table")}
    groups = [list(axis.iter("table")) for axis in aero.iter("axis")]
    groups += [[t] for t in aero.iter("table") if id(t) not in in_axes]
    lo, hi = -math.inf, math.inf
    for tables in groups:
        spans = [(min(p), max(p)) for p in (_table_points(t, angle) for t in tables) if p and len(p) > 2]
        if spans:
            lo, hi = max(lo, min(s[0] for s in spans)), min(hi, max(s[1] for s in spans))
    return (lo, hi) if lo < hi else default


def write_bare_airframe(airframe: Airframe, tmp: str) -> None:
    """Copy the aircraft folder into ``tmp/aircraft`` with its flight controls replaced by bare declarations.

    The autopilot and the dropped systems go (they would fight the surfaces), and so do input and
    output sections (they would open sockets or write files). The linkage components stay, after
    the declarations, so they compute from the surfaces written at each step.
    """
    aircraft = airframe.name
    source = aircraft_folder(aircraft)
    target = os.path.join(tmp, "aircraft", aircraft)
    shutil.copytree(source, target)
    tree = ET.parse(os.path.join(source, f"{aircraft}.xml"))
    config = tree.getroot()
    fcs = _section(config, "flight_control", source)
    linkage = {c.get("name", "").strip(): c for c in fcs.iter() if c.tag in _LINKAGE_TAGS}
    for index, element in enumerate(config.findall("system")):
        if index in airframe.dropped_systems:
            config.remove(element)
    position = len(config)
    for tag in ("flight_control", "autopilot", "input", "output"):
        for element in config.findall(tag):
            if tag == "flight_control":
                position = list(config).index(element)
            config.remove(element)
    bare = ET.Element("flight_control", name="sidplan bare airframe: surfaces written directly")
    for prop in sorted(airframe.declared):
        ET.SubElement(bare, "property").text = prop
    if airframe.linkage:
        channel = ET.SubElement(bare, "channel", name="sidplan: the aircraft's own mechanical linkage")
        for name in airframe.linkage:
            channel.append(linkage[name])
    config.insert(min(position, len(config)), bare)
    tree.write(os.path.join(target, f"{aircraft}.xml"), encoding="utf-8", xml_declaration=True)

"""Cases as data: a TOML file per problem, loaded into frozen dataclasses.

Every key has a type, a unit, an allowed range and a one-line meaning, given
once in the dataclass fields below (the schema). Loading rejects unknown keys
(with the nearest known key), wrong types and out-of-range values, naming the
file, the key, the value and what is allowed, before any Fortran runs.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import CaseError
from .kernels import KERNEL_ALIASES, KERNEL_IDS, kernel_name, support_factor
from .paths import NAME_RULE, is_safe_name
from .search import SEARCH_METHODS

FLOWCHART_ROUTINES: tuple[str, ...] = (
    "initial_conditions",
    "boundary_conditions",
    "neighbour_search",
    "pressure",
    "kernel_definition",
    "mass_conservation",
    "surface_forces",
    "external_forces",
    "energy_equation",
    "momentum_equation",
    "time_integration",
    "output",
    "accuracy",
)
"""The 13 routines of the paper's flowchart (Fig. 8), in its order."""


def _spec(default: Any, unit: str, doc: str, check: Callable[[Any], bool] | None = None,
          allowed: str = "", choices: tuple[str, ...] = ()) -> Any:
    """A schema entry: default value plus unit, meaning and allowed values."""
    meta = {"unit": unit, "doc": doc, "check": check, "allowed": allowed, "choices": choices}
    return field(default=default, metadata=meta)


def _positive(v: float) -> bool:
    return v > 0


def _length(v: float) -> bool:
    """A length in metres that squares and sums without overflow or underflow."""
    return 1e-6 <= v <= 1e6


def _non_negative(v: float) -> bool:
    return v >= 0


def _temperature(v: float) -> bool:
    """A temperature in degC: from absolute zero to a million degrees, so that sums and
    squares of temperatures stay finite."""
    return -273.15 <= v <= 1e6


TEMPERATURE_RANGE = "-273.15 to 1e6"

FLOAT_MOST = 1e12
"""No float key may be larger than this in magnitude: products of a few keys stay finite."""

FIGURE_TIMES_MOST = 16
"""The most snapshots Fig. 12 / Fig. 14 draw (output.figure_times), one panel each."""


def _safe_name(v: str) -> bool:
    return is_safe_name(v)


@dataclass(frozen=True)
class CaseInfo:
    name: str = _spec("heat_plate", "", "name of the case, used in outputs", _safe_name,
                      NAME_RULE)
    problem: str = _spec("heat_diffusion", "", "which physics the case solves",
                         choices=("heat_diffusion", "still_tank", "dam_break"))
    description: str = _spec("", "", "one line shown by `pysph-edu list`",
                             lambda v: v.isprintable() and len(v) <= 500,
                             "one line of printable text, up to 500 characters")


@dataclass(frozen=True)
class Geometry:
    plate_length: float = _spec(1.0, "m", "side L of the square plate", _length, "1e-6 to 1e6")
    particles_per_side: int = _spec(50, "", "real particles along each side (np_side)",
                                    lambda v: 4 <= v <= 1000, "4 to 1000")


@dataclass(frozen=True)
class Physics:
    diffusivity: float = _spec(1.0, "m^2/s", "thermal diffusivity alpha",
                               lambda v: 1e-12 <= v <= 1e6, "1e-12 to 1e6")
    initial_temperature: float = _spec(0.0, "degC", "T0 of every real particle at t = 0",
        _temperature, TEMPERATURE_RANGE)
    t_left: float = _spec(0.0, "degC", "temperature of the left side",
        _temperature, TEMPERATURE_RANGE)
    t_right: float = _spec(0.0, "degC", "temperature of the right side",
        _temperature, TEMPERATURE_RANGE)
    t_bottom: float = _spec(0.0, "degC", "temperature of the bottom side",
        _temperature, TEMPERATURE_RANGE)
    t_top: float = _spec(100.0, "degC", "temperature of the top side",
        _temperature, TEMPERATURE_RANGE)


@dataclass(frozen=True)
class Numerics:
    kernel: str = _spec("cubic_spline", "", "smoothing function W (Section 3)",
                        choices=tuple(KERNEL_IDS) + tuple(KERNEL_ALIASES))
    support_radius: float = _spec(2.5, "dx", "radius kh of the influence domain",
                                  lambda v: 1.0 <= v <= 10.0, "1 to 10 (in particle spacings)")
    dt: float = _spec(1.0e-5, "s", "time step", _positive,
                      "> 0 and at most the explicit stability limit")
    t_max: float = _spec(2.0, "s", "simulated time at which the run stops in any case",
                         _positive, "> 0")
    steady_tolerance: float = _spec(1.0e-6, "degC", "eps: stop when max |dT| per step <= eps",
                                    _positive, "> 0")
    boundary: str = _spec("type1", "", "virtual particles: type1 on the contour, type2 mirrored",
                          choices=("type1", "type2"))
    virtual_spacing: float = _spec(0.5, "dx", "spacing of type I virtual particles",
                                   lambda v: 0.05 <= v <= 1.0, "0.05 to 1 (in particle spacings)")
    search: str = _spec("direct", "", "neighbour search (Fig. 3)", choices=tuple(SEARCH_METHODS))
    series_terms: int = _spec(500, "", "odd terms of the reference series (the author used 45)",
                              lambda v: 1 <= v <= 100000, "1 to 100000")
    laplacian: str = _spec("brookshaw", "", "the Laplacian: Eq. (13) (brookshaw), its CSPM "
                           "correction (cspm, as routines.cspm) or the second-order consistent "
                           "one (consistent)", choices=("brookshaw", "cspm", "consistent"))
    jitter: float = _spec(0.0, "dx", "real particles moved at random by up to this much in x and "
                          "y (beyond the paper's lattice)", lambda v: 0.0 <= v <= 0.3, "0 to 0.3")
    jitter_seed: int = _spec(20161106, "", "seed of the jitter", lambda v: v >= 0, ">= 0")


OUTPUT_FORMATS = ("npz", "vtk", "both")


@dataclass(frozen=True)
class Output:
    every: int = _spec(2000, "steps", "write a snapshot every this many steps",
                       _positive, ">= 1")
    format: str = _spec("npz", "", "snapshot files: npz, VTK XML (.vtu + .pvd) or both",
                        choices=OUTPUT_FORMATS)


@dataclass(frozen=True)
class Routines:
    """Which routines of the flowchart (Fig. 8) the case switches on, plus CSPM."""

    initial_conditions: bool = _spec(True, "", "step 1: positions, temperatures")
    boundary_conditions: bool = _spec(True, "", "step 2: the virtual particles; off: none, the "
                                      "edges are cut supports and no heat crosses them")
    neighbour_search: bool = _spec(True, "", "step 3: pair search")
    pressure: bool = _spec(False, "", "step 4: equation of state")
    kernel_definition: bool = _spec(True, "", "step 5: kernel values")
    mass_conservation: bool = _spec(False, "", "step 6: density")
    surface_forces: bool = _spec(False, "", "step 7: pressure and viscous forces")
    external_forces: bool = _spec(False, "", "step 8: gravity, wall forces")
    energy_equation: bool = _spec(True, "", "step 9: dT/dt = alpha lap T (Eqs. 11, 13); off: "
                                  "dT/dt = 0, the first step is steady")
    momentum_equation: bool = _spec(False, "", "step 10: accelerations")
    time_integration: bool = _spec(True, "", "step 11: explicit Euler")
    output: bool = _spec(True, "", "step 12: snapshots (off: final.npz and summary.json only)")
    accuracy: bool = _spec(True, "", "step 13: steady-state test (off: the run goes to t_max)")
    cspm: bool = _spec(False, "", "CSPM correction of the Laplacian near the contour")

    def enabled(self) -> list[str]:
        """Names of the routines switched on, in the flowchart's order."""
        return [f.name for f in fields(self) if getattr(self, f.name)]


@dataclass(frozen=True)
class FluidGeometry:
    column_width: float = _spec(0.146, "m", "width a of the water column", _length,
                                "1e-6 to 1e6")
    column_height: float = _spec(0.292, "m", "height of the water column (2a)", _length,
                                 "1e-6 to 1e6")
    tank_width: float = _spec(0.584, "m", "inner width of the tank (4a)", _length,
                              ">= column_width, up to 1e6")
    tank_height: float = _spec(0.584, "m", "height of the side walls", _length,
                               ">= column_height, up to 1e6")
    dx: float = _spec(0.146 / 32, "m", "initial particle spacing", _length, "1e-6 to 1e6")


@dataclass(frozen=True)
class FluidPhysics:
    rho0: float = _spec(1000.0, "kg/m^3", "density at rest", _positive, "> 0")
    gravity: float = _spec(9.81, "m/s^2", "magnitude of gravity, pointing down",
                           lambda v: 0 <= v <= 1000.0, "0 to 1000")
    viscosity: float = _spec(1.0e-6, "m^2/s", "kinematic viscosity nu (Morris term)",
                             _non_negative, ">= 0")
    sound_speed_factor: float = _spec(10.0, "", "c0 = factor * sqrt(2 g column_height)",
                                      lambda v: 1.0 <= v <= 100.0, "1 to 100")
    gamma: float = _spec(7.0, "", "exponent of the Tait equation (Eq. 8)",
                         lambda v: 1.0 <= v <= 10.0, "1 to 10")


@dataclass(frozen=True)
class FluidNumerics:
    kernel: str = _spec("cubic_spline", "", "smoothing function W (Section 3)",
                        choices=tuple(KERNEL_IDS) + tuple(KERNEL_ALIASES))
    h_factor: float = _spec(1.3, "dx", "smoothing length h in particle spacings",
                            lambda v: 0.5 <= v <= 3.0, "0.5 to 3")
    integrator: str = _spec("leapfrog", "", "time integration (step 11)",
                            choices=("leapfrog", "predictor_corrector"))
    courant: float = _spec(0.2, "", "Courant number of the acoustic limit",
                           lambda v: 0.0 < v <= 1.0, "0 < C <= 1")
    t_end: float = _spec(1.0, "s", "simulated time at the end of the run", _positive, "> 0")
    boundary: str = _spec("type2", "", "walls: type2 layers (Adami), type1 contour (Lennard-Jones)"
                          " or reflection off planes", choices=("type2", "type1", "reflection"))
    wall: str = _spec("free_slip", "", "type II walls: free slip (wall particles at rest) or "
                      "no slip (mirrored velocity)", choices=("free_slip", "no_slip"))
    density: str = _spec("continuity", "", "density by the continuity equation (Eq. 9) or by "
                         "summation (Eq. 4)", choices=("continuity", "summation"))
    pressure: str = _spec("full", "", "full Tait pressure with gravity, or Batchelor's modified "
                          "pressure (gravity absorbed)", choices=("full", "modified"))
    av_alpha: float = _spec(0.1, "", "alpha of Monaghan's artificial viscosity", _non_negative,
                            ">= 0")
    av_beta: float = _spec(0.0, "", "beta of Monaghan's artificial viscosity", _non_negative,
                           ">= 0")
    contour: bool = _spec(False, "", "type II walls: add type I virtual particles on the wall "
                          "planes, every dx/2, that repel with the Lennard-Jones force (the two "
                          "types of Fig. 6 together, as Liu & Liu 2003 use them; type1 walls "
                          "are that line alone)")
    lj_strength: float = _spec(5.0, "g H", "D of the Lennard-Jones wall force, in g column_height",
                               _positive, "> 0")
    lj_r0: float = _spec(0.5, "dx", "cut-off r0 of the Lennard-Jones force",
                         lambda v: 0.05 <= v <= 2.0, "0.05 to 2 (in dx)")
    restitution: float = _spec(1.0, "", "restitution e of reflections off the walls",
                               lambda v: 0.0 <= v <= 1.0, "0 to 1")
    wall_backstop: bool = _spec(False, "", "with type1/type2 walls, reflect any particle that "
                                "crosses a wall plane anyway (counted as wall_bounces); off in "
                                "every bundled case, so that particles_outside can fail")
    diffusion_delta: float = _spec(0.1, "", "delta of the density diffusion term "
                                   "(routines.density_diffusion)", lambda v: 0.0 <= v <= 1.0,
                                   "0 to 1")
    diffusion_form: str = _spec("fourtakas", "", "density diffusion with the hydrostatic part "
                                "taken out (Fourtakas et al. 2019) or the plain Molteni-Colagrossi "
                                "term", choices=("fourtakas", "molteni_colagrossi"))
    dt_floor: float = _spec(1.0e-8, "s", "a time step below this stops the run", _positive, "> 0")
    fixed_dt: float = _spec(0.0, "s", "a fixed time step instead of the CFL one (0: CFL)",
                            _non_negative, ">= 0 (0 means the CFL condition), at most the "
                            "acoustic limit courant h / c0")
    allow_unstable_dt: bool = _spec(False, "", "accept a fixed_dt above the acoustic limit "
                                    "(an experiment in instability)")
    max_density_deviation: float = _spec(0.5, "", "|rho/rho0 - 1| above this stops the run",
                                         lambda v: 0.0 < v <= 10.0, "0 < value <= 10")
    search: str = _spec("grid", "", "neighbour search (Fig. 3), every step",
                        choices=tuple(SEARCH_METHODS))


@dataclass(frozen=True)
class FluidOutput:
    interval: float = _spec(0.05, "s", "simulated time between snapshots", _positive, "> 0")
    figure_times: tuple = _spec((0.0, 0.25, 0.5, 0.75, 1.0), "s",
                                "times of the snapshots drawn in Fig. 12 / Fig. 14")
    format: str = _spec("npz", "", "snapshot files: npz, VTK XML (.vtu + .pvd) or both",
                        choices=OUTPUT_FORMATS)


@dataclass(frozen=True)
class FluidRoutines:
    """Which routines of the flowchart (Fig. 8) a fluid case switches on."""

    initial_conditions: bool = _spec(True, "", "step 1: positions, velocities, densities")
    boundary_conditions: bool = _spec(True, "", "step 2: the walls, of any type (off: no "
                                      "walls, the water falls out of the tank)")
    neighbour_search: bool = _spec(True, "", "step 3: pair search, every step")
    pressure: bool = _spec(True, "", "step 4: Tait equation of state (Eq. 8); off: P = 0 in "
                           "the fluid, nothing resists compression")
    kernel_definition: bool = _spec(True, "", "step 5: kernel values per pair")
    mass_conservation: bool = _spec(True, "", "step 6: density (Eq. 4 or 9, with its "
                                    "diffusion); off: the density, so P, never changes")
    density_diffusion: bool = _spec(False, "", "step 6: delta-SPH density diffusion in Eq. (9)")
    surface_forces: bool = _spec(True, "", "step 7: pressure gradient (Eq. 6) and the viscous "
                                 "terms below; off: none of them")
    artificial_viscosity: bool = _spec(True, "", "step 7: Monaghan's artificial viscosity")
    morris_viscosity: bool = _spec(False, "", "step 7: laminar viscosity (Eq. 14)")
    external_forces: bool = _spec(True, "", "step 8: gravity (off: none; with the modified "
                                  "pressure, its hydrostatic part pushes the water up)")
    energy_equation: bool = _spec(False, "", "step 9: not used (isothermal)")
    momentum_equation: bool = _spec(True, "", "step 10: accelerations; off: dv/dt = 0, the "
                                    "particles keep their velocities")
    time_integration: bool = _spec(True, "", "step 11: leap-frog or predictor-corrector")
    output: bool = _spec(True, "", "step 12: snapshots (off: final.npz and summary.json only)")
    accuracy: bool = _spec(True, "", "step 13: checks for blow-up (NaN, dt collapse); counted "
                           "as accuracy_checks")
    cspm: bool = _spec(False, "", "CSPM correction of density and pressure gradient")

    def enabled(self) -> list[str]:
        """Names of the routines switched on, in the flowchart's order."""
        return [f.name for f in fields(self) if getattr(self, f.name)]


SECTIONS: dict[str, type] = {
    "case": CaseInfo,
    "geometry": Geometry,
    "physics": Physics,
    "numerics": Numerics,
    "output": Output,
    "routines": Routines,
}
FLUID_SECTIONS: dict[str, type] = {
    "case": CaseInfo,
    "geometry": FluidGeometry,
    "physics": FluidPhysics,
    "numerics": FluidNumerics,
    "output": FluidOutput,
    "routines": FluidRoutines,
}
SCHEMAS: dict[str, dict[str, type]] = {
    "heat_diffusion": SECTIONS,
    "still_tank": FLUID_SECTIONS,
    "dam_break": FLUID_SECTIONS,
}
"""The sections of a case, by problem."""

# Routines that a heat-diffusion case must have, and those it cannot use.
_STARTS = "a run starts from the particles this step sets up"
_LOOP = "the loop is the time integration: without it nothing would be a run"
_PAIRS = "every SPH sum runs over the pairs this step finds"
_KERNEL = "every SPH sum weighs its pairs by the kernel"
_NO_FLOW = "the plate has no flow (Section 5.1)"
FIXED_ROUTINES: dict[str, dict[str, tuple[bool, str]]] = {
    "heat_diffusion": {
        "initial_conditions": (True, _STARTS), "neighbour_search": (True, _PAIRS),
        "kernel_definition": (True, "the Laplacian's weights are the kernel's derivative"),
        "pressure": (False, _NO_FLOW), "mass_conservation": (False, _NO_FLOW),
        "surface_forces": (False, _NO_FLOW), "external_forces": (False, _NO_FLOW),
        "momentum_equation": (False, _NO_FLOW), "time_integration": (True, _LOOP),
    },
    "fluid": {
        "initial_conditions": (True, _STARTS), "neighbour_search": (True, _PAIRS),
        "kernel_definition": (True, _KERNEL),
        "energy_equation": (False, "the fluid cases are isothermal"),
        "time_integration": (True, _LOOP),
    },
}
"""The [routines] flags that are not switches for a problem: their value and why. Every
other flag switches its stage of Fig. 8 on or off, for every wall type (docs/case_keys.md)."""


def fixed_routines(problem: str) -> dict[str, tuple[bool, str]]:
    """The fixed [routines] flags of a problem (heat_diffusion, still_tank, dam_break)."""
    return FIXED_ROUTINES["heat_diffusion" if problem == "heat_diffusion" else "fluid"]


@dataclass(frozen=True)
class Case:
    """A fully resolved case: every key has a value of the right type and range."""

    case: CaseInfo
    geometry: Any
    physics: Any
    numerics: Any
    output: Any
    routines: Any
    source: str = "<defaults>"

    @property
    def name(self) -> str:
        return self.case.name

    def with_(self, **overrides: Any) -> Case:
        """A copy with some keys changed (bare ``key`` or ``section.key``), re-validated."""
        data = self.as_dict()
        for key, value in overrides.items():
            section, name = _locate(key, self.source, SCHEMAS[self.case.problem])
            data[section][name] = value
        return _build(data, self.source)

    @classmethod
    def load(cls, name_or_path: str | Path, **overrides: Any) -> Case:
        """``Case.load("dam_break", dx=0.005)``: :func:`load_case` with keyword overrides."""
        return load_case(name_or_path, overrides)

    def run(self, out_dir: str | Path | None = None, progress: bool = False,
            resume: bool = False, overwrite: bool = False) -> Any:
        """Run the case (the plate, a tank or the dam break): :func:`pysph_edu.driver.run`.

        The result has ``summary`` (the figures of ``summary.json``) and the final
        fields; ``pysph_edu.draw(result)`` draws the paper's figures for it.
        A new run refuses a non-empty ``out_dir`` unless ``overwrite``, which
        removes the files of the earlier run there (and nothing else) first.
        """
        # the one import that points up the layers (tests/test_layers.py): a case runs itself
        from .driver import run

        return run(self, out_dir=out_dir, progress=progress, resume=resume, overwrite=overwrite)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """The case as nested plain data, as written to ``summary.json``."""
        return {s: dataclasses.asdict(getattr(self, s)) for s in SCHEMAS[self.case.problem]}


def _locate(key: str, source: str, sections: Mapping[str, type] = SECTIONS) -> tuple[str, str]:
    """Section and field of a key given bare (``dt``) or qualified (``numerics.dt``)."""
    SECTIONS = sections  # noqa: N806 - the schema of the case's problem
    if "." in key:
        section, name = key.split(".", 1)
        if section in SECTIONS and name in {f.name for f in fields(SECTIONS[section])}:
            return section, name
    else:
        owners = [s for s, cls in SECTIONS.items() if key in {f.name for f in fields(cls)}]
        if len(owners) == 1:
            return owners[0], key
        if len(owners) > 1:
            raise CaseError(f"{source}: key {key!r} is ambiguous; write one of "
                            + ", ".join(f"{s}.{key}" for s in owners))
    known = [f"{s}.{f.name}" for s, cls in SECTIONS.items() for f in fields(cls)]
    known += [f.name for cls in SECTIONS.values() for f in fields(cls)]
    near = difflib.get_close_matches(key, known, n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise CaseError(f"{source}: unknown key {key!r}{hint}")


def _coerce(value: Any, ftype: type, where: str) -> Any:
    """Check a TOML value against the field's type (ints are accepted for floats)."""
    if ftype is bool:
        if isinstance(value, bool):
            return value
    elif ftype is int:
        if isinstance(value, float) and value.is_integer() and abs(value) <= 2**53:
            value = int(value)
        if isinstance(value, int) and not isinstance(value, bool):
            if abs(value) > 2**53:
                raise CaseError(f"{where} = {value!r}: allowed a whole number of magnitude at "
                                "most 2**53")
            return value
    elif ftype is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value) or abs(value) > FLOAT_MOST:
                raise CaseError(f"{where} = {value!r}: allowed a finite number of magnitude "
                                f"at most {FLOAT_MOST:.0e}")
            return float(value)
    elif ftype is str:
        if isinstance(value, str):
            return value
    elif ftype is tuple:
        if isinstance(value, (list, tuple)) and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            if not all(math.isfinite(v) and abs(v) <= FLOAT_MOST for v in value):
                raise CaseError(f"{where} = {value!r}: allowed finite numbers only, of "
                                f"magnitude at most {FLOAT_MOST:.0e}")
            if len(value) > FIGURE_TIMES_MOST:
                raise CaseError(f"{where}: {len(value)} values; allowed at most "
                                f"{FIGURE_TIMES_MOST} (one panel of the figure each)")
            return tuple(float(v) for v in value)
        raise CaseError(f"{where} = {value!r}: expected a list of numbers")
    raise CaseError(f"{where} = {value!r}: expected {ftype.__name__}, got {type(value).__name__}")


_TYPES = {"bool": bool, "int": int, "float": float, "str": str, "tuple": tuple}


def _problem(data: Mapping[str, Any], source: str) -> str:
    """The problem a case file names, which decides its schema."""
    info = data.get("case", {})
    problem = info.get("problem", "heat_diffusion") if isinstance(info, Mapping) else None
    if not isinstance(problem, str) or problem not in SCHEMAS:
        raise CaseError(f"{source}: case.problem = {problem!r}: allowed values are "
                        + ", ".join(SCHEMAS))
    return str(problem)


def _needs(source: str) -> str:
    return (f"{source}: a case file needs a [case] table with its name (and its problem: "
            f"{', '.join(SCHEMAS)}; heat_diffusion if omitted), then the keys of that problem "
            "that differ from the defaults (`pysph-edu keys`), e.g. cases/heat_plate.toml")


def _shown(name: str) -> str:
    """A key as a message shows it: as it is, or quoted with its escapes when it holds a
    newline, an ANSI escape or another control character."""
    return name if name.isprintable() else repr(name)


def _build(data: Mapping[str, Any], source: str,
           given: Mapping[tuple[str, str], str] | None = None) -> Case:
    """Validate nested data against the schema and build the frozen case."""
    SECTIONS = SCHEMAS[_problem(data, source)]  # noqa: N806 - the schema of this problem
    unknown = [s for s in data if s not in SECTIONS]
    for s in unknown:
        near = difflib.get_close_matches(s, list(SECTIONS), n=1)
        hint = f"; did you mean [{near[0]}]?" if near else ""
        raise CaseError(f"{source}: unknown section [{_shown(s)}]{hint}; allowed: "
                        + ", ".join(f"[{k}]" for k in SECTIONS))
    built: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        raw = data.get(section, {})
        if not isinstance(raw, Mapping):
            raise CaseError(f"{source}: [{section}] must be a table, got {raw!r}")
        names = {f.name: f for f in fields(cls)}
        for key in raw:
            if key not in names:
                near = difflib.get_close_matches(key, list(names), n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise CaseError(f"{source}: unknown key {section}.{_shown(key)}{hint}")
        values = {}
        for name, f in names.items():
            # a value from --set is named as the user typed it, the file's by file and key
            where = (f"--set {given[(section, name)]}: {section}.{name}"
                     if given and (section, name) in given else f"{source}: {section}.{name}")
            value = _coerce(raw[name], _TYPES[f.type] if isinstance(f.type, str) else f.type,
                            where) if name in raw else f.default
            meta = f.metadata
            if meta["choices"] and value not in meta["choices"]:
                raise CaseError(f"{where} = {value!r}: allowed values are "
                                + ", ".join(meta["choices"]))
            if meta["check"] is not None and not meta["check"](value):
                unit = f" (unit: {meta['unit']})" if meta["unit"] else ""
                raise CaseError(f"{where} = {value!r}: allowed {meta['allowed']}{unit}")
            values[name] = value
        if section == "numerics":
            values["kernel"] = kernel_name(values["kernel"])
        built[section] = cls(**values)
    info = data.get("case")
    if not isinstance(info, Mapping) or "name" not in info:
        raise CaseError(_needs(source))
    case = Case(source=source, **built)
    _check_combinations(case)
    return case


def case_from_dict(data: Mapping[str, Any], source: str) -> Case:
    """A case from nested plain data, as :meth:`Case.as_dict` gives it (a run's
    ``summary.json`` keeps it as ``resolved_case``), validated as a file would be."""
    return _build(data, source)


MOST_STEPS = 10**9
"""The most time steps a run may ask for (t_max / dt, or t_end over the acoustic step)."""

DIRECT_SEARCH_MOST = 200
"""Particles per side up to which the plate may use the direct search (8e8 pair tests)."""


def _check_fixed(case: Case) -> None:
    """A flag that is not a switch for the problem keeps its value (FIXED_ROUTINES)."""
    for name, (value, why) in fixed_routines(case.case.problem).items():
        if getattr(case.routines, name) != value:
            raise CaseError(f"{case.source}: routines.{name} = {str(not value).lower()}: fixed "
                            f"at {str(value).lower()} for problem {case.case.problem}: {why}")


def _check_combinations(case: Case) -> None:
    """Rules that involve several keys."""
    if case.case.problem != "heat_diffusion":
        _check_fixed(case)
        _check_fluid(case)
        return
    _check_fixed(case)
    sr = case.numerics.support_radius  # Section 3: at least 21 particles in a 2D support
    inside = sum(1 for i in range(-11, 12) for j in range(-11, 12) if i * i + j * j < sr * sr)
    if inside < 21:
        raise CaseError(f"{case.source}: numerics.support_radius = {sr!r}: the support holds "
                        f"{inside} particles of the lattice; the paper asks for at least 21 in 2D "
                        "(Liu & Liu 2003): allowed support_radius >= 2.24 (in dx)")
    if case.routines.cspm and case.numerics.laplacian == "consistent":
        raise CaseError(f"{case.source}: routines.cspm = true with numerics.laplacian = "
                        "'consistent': the consistent Laplacian needs no correction; allowed: "
                        "one of them")
    n = case.geometry.particles_per_side
    if case.numerics.search == "direct" and n > DIRECT_SEARCH_MOST:
        raise CaseError(f"{case.source}: numerics.search = 'direct' with {n} particles per side: "
                        f"the direct search tests every pair ({n**4 / 2:.2g} of them); allowed up "
                        f"to {DIRECT_SEARCH_MOST} per side, or search = 'grid'")
    if case.numerics.t_max / case.numerics.dt > MOST_STEPS:
        raise CaseError(f"{case.source}: numerics.t_max = {case.numerics.t_max!r}: "
                        f"{case.numerics.t_max / case.numerics.dt:.3g} steps of dt = "
                        f"{case.numerics.dt!r} s; allowed at most {MOST_STEPS:.0e} steps")
    if case.numerics.dt > case.numerics.t_max:
        raise CaseError(f"{case.source}: numerics.dt = {case.numerics.dt!r}: allowed at most "
                        f"numerics.t_max = {case.numerics.t_max!r}")


def sound_speed(case: Case) -> float:
    """c0 of Eq. (8): ten times (sound_speed_factor) the free-fall speed sqrt(2 g H) of the
    column (Monaghan 1994), or the factor itself in m/s without gravity."""
    p = case.physics
    if p.gravity > 0:
        return p.sound_speed_factor * math.sqrt(2.0 * p.gravity * case.geometry.column_height)
    return p.sound_speed_factor


def acoustic_dt(case: Case) -> float:
    """The CFL step of a fluid at rest, courant h / c0: the largest stable fixed_dt."""
    n = case.numerics
    return n.courant * n.h_factor * case.geometry.dx / sound_speed(case)


def _check_fluid(case: Case) -> None:
    """Rules of the fluid cases that involve several keys."""
    g, n, src = case.geometry, case.numerics, case.source
    steps = n.t_end / (n.fixed_dt if n.fixed_dt > 0 else acoustic_dt(case))
    if not steps <= MOST_STEPS:
        raise CaseError(f"{src}: numerics.t_end = {n.t_end!r}: about {steps:.3g} time steps; "
                        f"allowed at most {MOST_STEPS:.0e}")
    if any(t < 0 for t in case.output.figure_times):
        raise CaseError(f"{src}: output.figure_times = {list(case.output.figure_times)!r}: "
                        "allowed times >= 0")
    if n.fixed_dt > acoustic_dt(case) * (1 + 1e-12) and not n.allow_unstable_dt:
        raise CaseError(f"{src}: numerics.fixed_dt = {n.fixed_dt!r}: above the acoustic "
                        f"stability limit courant h / c0 = {acoustic_dt(case):.4g} s; allowed "
                        "at most that, or set allow_unstable_dt = true to watch it blow up")
    if n.fixed_dt > n.t_end:
        raise CaseError(f"{src}: numerics.fixed_dt = {n.fixed_dt!r}: allowed at most "
                        f"numerics.t_end = {n.t_end!r}")
    if g.column_width > g.tank_width:
        raise CaseError(f"{src}: geometry.column_width = {g.column_width!r}: allowed at most "
                        f"geometry.tank_width = {g.tank_width!r}")
    if g.column_height > g.tank_height:
        raise CaseError(f"{src}: geometry.column_height = {g.column_height!r}: allowed at most "
                        f"geometry.tank_height = {g.tank_height!r}")
    for key in ("column_width", "column_height"):
        cells = getattr(g, key) / g.dx
        if cells < 4:
            raise CaseError(f"{src}: geometry.dx = {g.dx!r}: allowed at most {key} / 4 = "
                            f"{getattr(g, key) / 4:.4g} m (at least 4 particles across)")
        if abs(cells - round(cells)) > 1e-6 * cells:
            raise CaseError(f"{src}: geometry.dx = {g.dx!r}: {key} = {getattr(g, key)!r} must be "
                            f"a whole number of spacings (it is {cells:.4f})")
    if case.case.problem == "still_tank" and abs(g.column_width - g.tank_width) > 1e-12:
        raise CaseError(f"{src}: geometry.column_width = {g.column_width!r}: a still tank is full "
                        f"from wall to wall: allowed column_width = tank_width = {g.tank_width!r} "
                        "(a narrower column is the dam_break problem)")
    if case.case.problem == "dam_break" and g.tank_width - g.column_width < 2 * g.dx:
        raise CaseError(f"{src}: geometry.tank_width = {g.tank_width!r}: the column fills the "
                        "tank, nothing can break; allowed tank_width > column_width + 2 dx")
    n_fluid = round(g.column_width / g.dx) * round(g.column_height / g.dx)
    if n_fluid > 2_000_000:
        raise CaseError(f"{src}: geometry.dx = {g.dx!r}: {n_fluid} fluid particles; allowed at "
                        "most 2,000,000")
    layers = math.ceil(support_factor(n.kernel) * n.h_factor)  # type II: what the support reaches
    n_wall = layers * (2 * g.tank_height + g.tank_width) / g.dx + 4 * layers**2
    if n_wall > 2_000_000:
        raise CaseError(f"{src}: geometry.dx = {g.dx!r}: walls of {g.tank_width!r} x "
                        f"{g.tank_height!r} m would hold about {n_wall:.3g} particles; allowed at "
                        "most 2,000,000")
    # Section 3 (Liu & Liu 2003): at least 21 particles in a 2D support, itself included
    k = support_factor(n.kernel)

    def in_support(h_factor: float) -> int:
        radius2 = (k * h_factor) ** 2
        return sum(1 for i in range(-25, 26) for j in range(-25, 26) if i * i + j * j < radius2)

    if in_support(n.h_factor) < 21:
        smallest = next(f / 100 for f in range(50, 301) if in_support(f / 100) >= 21)
        raise CaseError(f"{src}: numerics.h_factor = {n.h_factor!r}: with the {n.kernel} kernel "
                        f"the support holds {in_support(n.h_factor)} particles of the initial "
                        f"lattice; the paper asks for at least 21 in 2D: allowed h_factor >= "
                        f"{smallest:.2f}")
    if case.routines.density_diffusion and n.density != "continuity":
        raise CaseError(f"{src}: routines.density_diffusion = true with numerics.density = "
                        f"{n.density!r}: the diffusion term is part of the continuity equation; "
                        "allowed: numerics.density = 'continuity'")


def bundled_cases() -> dict[str, Path]:
    """Names and paths of the cases shipped with the package."""
    found: dict[str, Path] = {}
    for root in _case_dirs():
        for path in sorted(root.glob("*.toml")):
            found.setdefault(path.stem, path)
    return found


def _case_dirs() -> list[Path]:
    """Where bundled cases live: the installed package, then a source checkout."""
    dirs = [Path(str(resources.files("pysph_edu") / "cases"))]
    dirs.append(Path(__file__).resolve().parent.parent / "cases")
    return [d for d in dirs if d.is_dir()]


def resolve_case_path(name_or_path: str | Path) -> Path:
    """A case given as a path to a TOML file or as the name of a bundled case."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise CaseError(f"{path}: no such case file")
        return path
    cases = bundled_cases()
    if str(name_or_path) in cases:
        return cases[str(name_or_path)]
    near = difflib.get_close_matches(str(name_or_path), list(cases), n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise CaseError(f"no case named {str(name_or_path)!r}{hint}; bundled cases: "
                    + ", ".join(cases))


def load_case(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> Case:
    """Load, override and validate a case.

    Parameters
    ----------
    name_or_path : str or Path
        A TOML file, or the name of a bundled case (``"heat_plate"``).
    overrides : mapping, optional
        Keys (bare or ``section.key``) and values that replace the file's.

    Raises
    ------
    CaseError
        With a message naming the file, the key, the value and what is allowed.
    """
    path = resolve_case_path(name_or_path)
    source = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{source}: not valid TOML: {err}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{source}: not a text file") from None
    except RecursionError:
        raise CaseError(f"{source}: not a case file: tables or arrays nested too deep") from None
    if not data:
        raise CaseError(_needs(source))
    sections = SCHEMAS[_problem(data, source)]
    given: dict[tuple[str, str], str] = {}
    for key, value in (overrides or {}).items():
        section, name = _locate(key, f"--set {key}={value!r}", sections)
        data.setdefault(section, {})
        if not isinstance(data[section], dict):
            raise CaseError(f"{source}: [{section}] must be a table")
        data[section][name] = value
        given[(section, name)] = key
    return _build(data, source, given)


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` from the command line; the value is read as TOML, else as a string."""
    if "=" not in text:
        raise CaseError(f"--set {text!r}: expected key=value")
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key:
        raise CaseError(f"--set {text!r}: the key is empty")
    if any(c in key for c in "\n\r\x1b") or not key.isprintable():
        raise CaseError(f"--set {text!r}: the key has control characters")
    if "\n" in raw or "\r" in raw:  # one value, never a TOML document of several keys
        raise CaseError(f"--set {key}: the value spans several lines; give one value")
    try:
        parsed = tomllib.loads(f"v = {raw}")
        value = parsed["v"] if list(parsed) == ["v"] else raw
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def _shown_default(problem: str, section: str, f: Any) -> tuple[str, str]:
    """The default and the allowed values of a key as the tables show them, per problem."""
    meta = f.metadata
    allowed = meta["allowed"] or (", ".join(meta["choices"]) if meta["choices"] else "any")
    if section == "case" and f.name == "name":
        return "(required)", "a name for the outputs"
    fixed = fixed_routines(problem).get(f.name) if section == "routines" else None
    if fixed is not None:
        return repr(fixed[0]), f"fixed: {fixed[1]}"
    if section == "case" and f.name == "problem":
        if problem == "heat_diffusion":
            return repr(f.default), "heat_diffusion (the default when omitted)"
        return "(required)", "still_tank, dam_break"
    return repr(f.default), allowed


def schema_rows(problem: str = "heat_diffusion") -> list[tuple[str, str, str, str, str, str]]:
    """(key, type, unit, default, allowed, meaning) for every key of a problem's schema."""
    rows = []
    for section, cls in SCHEMAS[problem].items():
        for f in fields(cls):
            meta = f.metadata
            default, allowed = _shown_default(problem, section, f)
            ftype = f.type if isinstance(f.type, str) else f.type.__name__
            rows.append((f"{section}.{f.name}", ftype, meta["unit"], default, allowed,
                         meta["doc"]))
    return rows


def schema_markdown() -> str:
    """The documentation of every case key, as ``docs/case_keys.md`` holds it."""
    lines = ["# Case keys", "",
             "Generated by `pysph-edu keys --markdown` from the schema in `pysph_edu/case.py`;",
             "a test checks that this file is what the command prints.", ""]
    for problem, title in (("heat_diffusion", "Heat plate (`problem = \"heat_diffusion\"`)"),
                           ("dam_break", "Still tanks and dam break (`problem = \"still_tank\"` "
                                         "or `\"dam_break\"`)")):
        lines += [f"## {title}", "", "| key | type | unit | default | allowed | meaning |",
                  "|---|---|---|---|---|---|"]
        for key, ftype, unit, default, allowed, doc in schema_rows(problem):
            shown = default if default.startswith("(") else f"`{default}`"
            lines.append(f"| `{key}` | {ftype} | {unit} | {shown} | {allowed} | {doc} |")
        lines.append("")
    return "\n".join(lines)

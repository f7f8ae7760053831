"""The one registry of names: planners, airframes, controllers, plants, turbulence levels, plug-ins.

Scenario files, batch files and the CLI all read their names here, and each name list comes from
where the thing itself lives, so adding one is a one-place change (docs/architecture.md, "Where to change things"):

* planners: :data:`planners.names.OPTIMIZERS` (built by :mod:`planners.optimizer`);
* airframes: the files ``aircraft/airframes/<name>.toml`` (:func:`aircraft.airframe.airframe_names`);
* controllers: :data:`CONTROLLERS` below (factories that import :mod:`flight` only when called);
* plants: :data:`PLANTS`; refinements: :data:`REFINEMENTS`; turbulence levels: :data:`aircraft.plant.TURBULENCE_LEVELS`.

Planners and controllers may also be plug-ins, ``"package.module:Name"``: the one loader
(:func:`flightworthy.plugins.load_plugin`) imports them and checks that ``Name`` is a class with the
methods of its kind's contract.
Unknown names get a did-you-mean suggestion (:func:`flightworthy.settings.suggestion`). The package imports are lazy, so
importing this module costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable

from flightworthy import settings
from flightworthy.plugins import PLUGIN_CONTRACTS, PluginError, is_plugin, load_plugin
from flightworthy.protocols import Terrain

PLANTS = ("jsbsim", "point-mass")
# path refinements after planning (pipeline.planning.refine_plan): "nlp" is planners.refine
REFINEMENTS = ("nlp", "none")


def _nmpc(*, envelope, lags, options, wind_mps, terrain: Terrain, envelope_table=None):
    from flight.nmpc_factory import make_nmpc  # noqa: PLC0415 (CasADi only when a controller is built)

    # options.solver picks the real-time iteration (flight.nmpc_rti) or the converged sqpmethod
    return make_nmpc(envelope, lags, options, wind_mps=wind_mps, terrain=terrain, envelope_table=envelope_table)


def _l1(*, envelope, lags, options, wind_mps, terrain: Terrain, envelope_table=None):
    from flight.l1 import L1Controller  # noqa: PLC0415

    return L1Controller(envelope, options, wind_mps=wind_mps, envelope_table=envelope_table)


# name -> factory(envelope=, lags=, options=, wind_mps=, terrain=, envelope_table=) -> controller
# (plug-in controllers are built without envelope_table: their documented signature)
CONTROLLERS: dict[str, Callable] = {"nmpc": _nmpc, "l1": _l1}


def _nmpc_options(options):
    from flight.nmpc_options import nmpc_options  # noqa: PLC0415 (no CasADi: options only)

    return nmpc_options(options)


def _l1_options(options):
    from flight.l1 import l1_options  # noqa: PLC0415

    return l1_options(options)


def _planner_options(name: str):
    def read(options):
        from planners.optimizer import make_optimizer  # noqa: PLC0415

        return make_optimizer(name, options)

    return read


# name -> reader(options) raising a SettingsError (a ValueError) that lists every problem
CONTROLLER_OPTIONS: dict[str, Callable] = {"nmpc": _nmpc_options, "l1": _l1_options}


def options_reader(kind: str, name: str) -> Callable | None:
    """The function that validates ``[kind] options`` of a registered ``name`` (None for plug-ins)."""
    if kind == "controller":
        return CONTROLLER_OPTIONS.get(name)
    if kind == "planner" and name in planner_names():
        return _planner_options(name)
    return None


def planner_names() -> tuple[str, ...]:
    from planners.names import OPTIMIZERS  # noqa: PLC0415

    return tuple(OPTIMIZERS)


def planner_available(name: str) -> bool:
    """Whether a registered planner's optional extra (``planners.names.PLANNER_EXTRAS``) is installed; plug-ins: True."""
    import importlib.util  # noqa: PLC0415

    from planners.names import PLANNER_EXTRAS  # noqa: PLC0415

    extra = PLANNER_EXTRAS.get(name)
    return extra is None or importlib.util.find_spec(extra) is not None


def airframe_names() -> tuple[str, ...]:
    from aircraft.airframe import airframe_names as names  # noqa: PLC0415

    return tuple(names())


def controller_names() -> tuple[str, ...]:
    return tuple(CONTROLLERS)


def turbulence_levels() -> tuple[str, ...]:
    from aircraft.plant import TURBULENCE_LEVELS  # noqa: PLC0415

    return tuple(TURBULENCE_LEVELS)


NAMES: dict[str, Callable[[], tuple[str, ...]]] = {
    "planner": planner_names,
    "aircraft": airframe_names,
    "controller": controller_names,
    "plant": lambda: PLANTS,
    "turbulence": turbulence_levels,
}


def names(kind: str) -> tuple[str, ...]:
    """The registered names of ``kind`` ("planner", "aircraft", "controller", "plant", "turbulence")."""
    return NAMES[kind]()


did_you_mean = settings.suggestion  # " (did you mean 'x'?)" for the closest known name, or ""


def unknown_name(kind: str, name: str, known, *, plugins: bool = False) -> str:
    """The message for an unknown name: suggestion first, then what is known."""
    listed = ", ".join(f"'{k}'" for k in known)
    tail = " or 'package.module:Name'" if plugins else ""
    return f"unknown {kind} '{name}'{did_you_mean(name, known)}; expected one of {listed}{tail}"


def check_name(kind: str, name: str) -> str | None:
    """``None`` when ``name`` is a registered ``kind`` or a loadable plug-in of it; else the problem."""
    known = names(kind)
    if name in known:
        return None
    if kind in PLUGIN_CONTRACTS and is_plugin(name):
        try:
            load_plugin(name, kind=kind)
        except PluginError as error:
            return str(error)
        return None
    return unknown_name(kind, name, known, plugins=kind in PLUGIN_CONTRACTS)

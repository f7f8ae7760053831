"""The one plug-in loader: ``"package.module:Name"`` -> the class ``Name``, checked against its kind's contract.

Planners and controllers may be user classes named ``"package.module:Name"`` in a scenario, a batch
file or on the command line; the built-in planners are such references too
(:data:`planners.names.OPTIMIZERS` maps ``ipso`` to ``"planners.ipso:IPSO"``, ...), so a name and
its reference build the same object. :func:`load_plugin` imports the module, finds ``Name`` and,
for a ``kind``, checks that it is a class with the kind's methods (:data:`PLUGIN_CONTRACTS`) that
can be built the way that kind is built (:data:`PLUGIN_CONSTRUCTORS`), so that a wrong class is
refused when the file is read, not when its job runs:

* a planner is built as ``Name.from_options(options)`` when the class has that classmethod (the
  built-in planners: their options go through the settings engine), else as ``Name(options)``
  (:func:`build_planner`);
* a controller as ``Name(envelope=, lags=, options=, wind_mps=, terrain=)``.

Every problem is a :class:`PluginError` (a ``ValueError``) whose message says what is wrong, with a
did-you-mean for a misspelt class name. Standard library only.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Mapping
from typing import Any

from flightworthy.settings import suggestion

PLUGIN_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*")
# the methods a plug-in class of each kind must have (its contract, docs/architecture.md)
PLUGIN_CONTRACTS = {"planner": ("minimize",), "controller": ("reset", "step")}
# the arguments each kind's class is built with (pipeline.flying.make_controller passes real ones)
PLUGIN_CONSTRUCTORS = {
    "planner": ((None,), {}),
    "controller": ((), {"envelope": None, "lags": None, "options": None, "wind_mps": None, "terrain": None}),
}


class PluginError(ValueError):
    """A plug-in reference that cannot be loaded or is not of its kind; the message says why.

    ``missing_module`` is the name of the module whose import failed for want of it (an optional
    extra that is not installed), else None.
    """

    def __init__(self, message: str, *, missing_module: str | None = None):
        super().__init__(message)
        self.missing_module = missing_module


def is_plugin(name: str) -> bool:
    """True for a ``"package.module:Name"`` reference."""
    return PLUGIN_PATTERN.fullmatch(name) is not None


def load_plugin(ref: str, *, kind: str | None = None):
    """Import ``"package.module:Name"`` and return ``Name``; :class:`PluginError` says what is wrong.

    With ``kind`` ("planner" or "controller") ``Name`` must be a class with that kind's methods
    (:data:`PLUGIN_CONTRACTS`) that accepts the arguments it is built with (:data:`PLUGIN_CONSTRUCTORS`).
    """
    if not is_plugin(ref):
        raise PluginError(f"'{ref}' is not a plug-in reference 'package.module:Name'")
    module_name, _, attr = ref.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise PluginError(f"cannot import module '{module_name}' of plug-in '{ref}': {error}",
                          missing_module=getattr(error, "name", None)) from None
    except Exception as error:  # noqa: BLE001 (user code failing at import is the user's error to see)
        raise PluginError(f"importing module '{module_name}' of plug-in '{ref}' failed: {type(error).__name__}: {error}") from None
    if not hasattr(module, attr):
        public = [n for n in dir(module) if not n.startswith("_")]
        raise PluginError(f"module '{module_name}' has no '{attr}'{suggestion(attr, public)}")
    target = getattr(module, attr)
    if kind is not None:
        methods = PLUGIN_CONTRACTS[kind]
        missing = [m for m in methods if not callable(getattr(target, m, None))]
        if not inspect.isclass(target) or missing:
            needs = ", ".join(f"{m}()" for m in methods)
            raise PluginError(f"plug-in '{ref}' is not a {kind}: expected a class with {needs}, got {_describe(target)}")
        _check_constructor(ref, kind, target)
    return target


def build_planner(cls, options: Mapping[str, Any] | None = None):
    """A planner object of class ``cls``: ``cls.from_options(options)`` when it has one, else ``cls(options)``."""
    from_options = getattr(cls, "from_options", None)
    if callable(from_options):
        return from_options(options)
    return cls(dict(options or {}))


def _constructor(kind: str, target):
    if kind == "planner" and callable(getattr(target, "from_options", None)):
        return target.from_options, "from_options"
    return target, ""


def _check_constructor(ref: str, kind: str, target) -> None:
    """The class must accept the arguments its kind is built with, or it fails only when the job runs."""
    args, kwargs = PLUGIN_CONSTRUCTORS[kind]
    constructor, method = _constructor(kind, target)
    try:
        signature = inspect.signature(constructor)
    except (TypeError, ValueError):  # a builtin without a signature: nothing to check
        return
    try:
        signature.bind(*args, **kwargs)
    except TypeError as error:
        shown = ", ".join(["options"] * len(args) + [f"{k}=" for k in kwargs])
        called = f"{target.__name__}.{method}" if method else target.__name__
        raise PluginError(f"plug-in '{ref}' cannot be built as a {kind} {called}({shown}): {error}") from None


def _describe(target) -> str:
    if inspect.isclass(target):
        return f"class {target.__name__} without the methods"
    return type(target).__name__

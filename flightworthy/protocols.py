"""The seams between the floors: what a terrain, a plant, a controller and an optimizer offer.

Structural types (:class:`typing.Protocol`): any object with these members fits, a user class
named ``"package.module:Name"`` as well as the built-in ones. They sit on the ground floor so that
every package can name them in its signatures without importing another package; the values that
cross them (states, commands, bounds, results) belong to the floors that make them, and the
docstrings name those types.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


class HeightField(Protocol):
    """Any terrain's heights: ``height(x_m, y_m)`` in local ENU metres, vectorized (what a plant needs)."""

    def height(self, x_m, y_m) -> Any: ...


class Terrain(HeightField, Protocol):
    """What every terrain offers (``planners.terrain.GaussianPeaksTerrain`` and ``GridTerrain``):
    vectorized heights, the map bounds and the highest point."""

    @property
    def x_bounds_m(self) -> tuple[float, float]: ...

    @property
    def y_bounds_m(self) -> tuple[float, float]: ...

    @property
    def max_height_m(self) -> float: ...


@runtime_checkable
class Plant(Protocol):
    """A simulated aircraft under its autopilot (``aircraft.jsbsim_plant.JSBSimPlant``, ``aircraft.point_mass.PointMassPlant``).

    States are ``aircraft.types.AircraftState``, commands ``aircraft.types.Command``, initial
    conditions ``aircraft.types.InitialCondition``; ``termination`` is an
    ``aircraft.types.Termination`` once a terminal condition is met, else None.
    """

    dt_s: float
    termination: Any

    def reset(self, initial: Any, *, seed: int) -> Any:
        """Start a new flight trimmed at ``initial``; raises ``aircraft.types.TrimError``."""
        ...

    def step(self, command: Any) -> Any:
        """Advance one ``dt_s`` with ``command`` held; sets ``termination`` on a terminal condition."""
        ...

    def close(self) -> None: ...


class Controller(Protocol):
    """A tracking controller: ``reset(reference, state0)``, then ``step(state) -> (Command, ControllerStats)``.

    ``reference`` is a ``flight.reference.Reference``, states ``aircraft.types.AircraftState``; a
    step returns an ``aircraft.types.Command`` and a ``flight.controller.ControllerStats``.
    """

    name: str

    def reset(self, reference: Any, state0: Any) -> None: ...

    def step(self, state: Any) -> tuple[Any, Any]: ...


class Optimizer(Protocol):
    """A planner: ``minimize(fitness, bounds, *, rng, budget, callback) -> OptimizeResult``.

    ``fitness`` maps a ``(P, D)`` population to ``(P,)`` costs, ``bounds`` is a
    ``planners.optimizer.Bounds``, ``rng`` a ``numpy.random.Generator``; the result is a
    ``planners.optimizer.OptimizeResult`` (the contract: ``planners/optimizer.py``).
    """

    name: str

    def minimize(self, fitness: Any, bounds: Any, *, rng: Any, budget: int | None = None, callback: Any = None) -> Any: ...

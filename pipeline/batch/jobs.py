"""The jobs of a batch: the matrix of a batch file expanded into :class:`JobSpec`, with seeds and keys.

Expansion gives a deterministic list of jobs (scenario as listed, planner, controller, aircraft,
wind, repetition). Each job's seed comes from :func:`pipeline.seeds.derive_seed` over the root
seed and the job's own labels, so adding a scenario or a planner never changes the seeds of the
other jobs. ``settings_key`` hashes the job's fully resolved settings: ``--resume`` re-runs a job
whose settings changed. A job of a batch with ``turbulence_seeds = N > 1`` flies its plan N times
(:attr:`JobSpec.monte_carlo`, part of its key); with N = 1 the job, its key and its files are those
of a job that flies once.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from dataclasses import dataclass
from typing import Any

from pipeline import registry
from pipeline.config.batch_file import BatchConfig, MonteCarlo, WindCase
from pipeline.config.scenario import Scenario, WindConfig, load_scenario, with_aircraft
from pipeline.errors import ConfigError
from pipeline.flyability.report import terrain_warnings
from pipeline.planning import refine_method
from pipeline.seeds import derive_seed
from planners.optimizer import same_planner

SETTINGS_SCHEMA = 1  # bump when the meaning of a job's settings changes: --resume then re-runs all


@dataclass(frozen=True)
class JobSpec:
    """One job of a batch: a scenario with one planner, controller, aircraft, wind and repetition.

    Small and picklable: it travels to worker processes and Dask workers, which reload the
    scenario from ``scenario_ref``. ``settings_key`` is the hash of the fully resolved settings;
    ``--resume`` skips a job only when its finished report carries the same key.
    """

    scenario: str  # the scenario's name (first folder level)
    scenario_ref: str  # absolute file path or built-in name, as load_scenario takes it
    planner: str
    controller: str
    aircraft: str
    wind: WindCase
    repetition: int
    root_seed: int
    seed: int
    settings_key: str
    refine: str | None = None  # the batch's refinement for every job; None: the scenario's
    monte_carlo: MonteCarlo | None = None  # N > 1 flights of the plan in turbulence; None: one flight

    @property
    def rel_dir(self) -> str:
        """The job's folder below the batch output folder."""
        combo = "-".join(_folder_label(x) for x in (self.planner, self.controller, self.aircraft, self.wind.name))
        return f"{self.scenario}/{combo}/seed-{self.repetition}"

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        if self.monte_carlo is None:  # a job that flies once is written as it always was
            del data["monte_carlo"]
        data["rel_dir"] = self.rel_dir
        return data


def _folder_label(name: str) -> str:
    # plug-in planners are "package.module:Name": keep folder names portable
    return re.sub(r"[^A-Za-z0-9_]+", "_", name)


def scenario_wind_case(scenario: Scenario) -> WindCase:
    """The scenario's own wind as a named case: ``calm`` or e.g. ``w8at270_moderate``."""
    wind = scenario.wind
    from_deg = round(math.degrees(wind.from_rad) % 360.0, 6)
    if wind.speed_mps == 0.0 and wind.turbulence == "none":
        name = "calm"
    else:
        name = _folder_label(f"w{wind.speed_mps:g}at{from_deg:g}_{wind.turbulence}").lower()
    return WindCase(name=name, speed_mps=float(wind.speed_mps), from_deg=from_deg, turbulence=wind.turbulence)


def job_scenario(scenario: Scenario, spec: JobSpec):
    """The scenario with the job's planner, controller, aircraft and wind applied.

    Planner and controller options are specific to one implementation: they are kept only when
    the name is unchanged. The same function resolves settings for the resume key and for the run.
    """
    planner = scenario.planner
    if planner.name != spec.planner:  # the options stay with their class, named by its name or its reference
        planner = dataclasses.replace(planner, name=spec.planner, options=planner.options if same_planner(planner.name, spec.planner) else {})
    # the method the job will use (the mode's default resolved), so --refine nlp keeps a default run's key
    planner = dataclasses.replace(planner, refine=refine_method(scenario, spec.refine))
    controller = scenario.controller
    if controller.name != spec.controller:
        controller = dataclasses.replace(controller, name=spec.controller, options={})
    wind = WindConfig(speed_mps=spec.wind.speed_mps, from_rad=math.radians(spec.wind.from_deg), turbulence=spec.wind.turbulence)
    return with_aircraft(scenario, spec.aircraft).replace(planner=planner, controller=controller, wind=wind)


def settings_key(resolved_scenario_dict: dict, spec_fields: dict) -> str:
    """SHA-256 of the canonical JSON of a job's resolved settings."""
    payload = {"schema": SETTINGS_SCHEMA, "scenario": resolved_scenario_dict, "job": spec_fields}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def make_job(scenario: Scenario, *, scenario_ref: str, planner: str, controller: str, aircraft: str, wind: WindCase, repetition: int, root_seed: int,
             refine: str | None = None, monte_carlo: MonteCarlo | None = None) -> JobSpec:
    """One job: derive its seed and the key of its resolved settings."""
    seed = derive_seed(root_seed, scenario.name, planner, controller, aircraft, wind.name, repetition)
    draft = JobSpec(
        scenario=scenario.name, scenario_ref=scenario_ref, planner=planner, controller=controller,
        aircraft=aircraft, wind=wind, repetition=repetition, root_seed=root_seed, seed=seed, settings_key="", refine=refine,
        monte_carlo=monte_carlo,
    )
    resolved = job_scenario(scenario, draft).to_dict()
    fields = {"planner": planner, "controller": controller, "aircraft": aircraft, "wind": wind.to_dict(), "repetition": repetition, "seed": seed}
    if monte_carlo is not None:  # one flight keeps the key it always had (a resumed batch re-runs nothing)
        fields["monte_carlo"] = monte_carlo.to_dict()
    return dataclasses.replace(draft, settings_key=settings_key(resolved, fields))


def load_scenarios(config: BatchConfig) -> list:
    """Load (and so validate) every scenario of the batch; names must be unique."""
    scenarios, problems = [], []
    for ref in config.scenarios:  # every bad scenario is reported, not just the first
        try:
            scenarios.append(load_scenario(ref))
        except ConfigError as error:
            problems.extend(error.problems)
    if problems:
        raise ConfigError(problems[0], problems=problems)
    seen: dict[str, str] = {}
    for ref, scenario in zip(config.scenarios, scenarios):
        if scenario.name in seen:
            raise ConfigError(f"[batch] scenarios: two scenarios are named '{scenario.name}' ({seen[scenario.name]} and {ref}); "
                              "names must be unique (they name output folders)", file=config.source, key="batch.scenarios")
        seen[scenario.name] = ref
    return scenarios


def expand_jobs(config: BatchConfig, *, notify=None) -> list[JobSpec]:
    """Validate every scenario and expand the matrix into jobs, in a fixed order.

    Order: scenario (as listed), planner, controller, aircraft, wind, repetition. ``notify(text)``
    hears what each scenario's DEM file lacked (:func:`pipeline.flyability.report.terrain_warnings`).
    """
    scenarios = load_scenarios(config)
    if notify is not None:
        for scenario in scenarios:
            for text in terrain_warnings(scenario.to_dict().get("terrain") or {}):
                notify(f"{scenario.name}: {text}")
    _check_names(config)
    jobs = []
    for ref, scenario in zip(config.scenarios, scenarios):
        for planner in config.planners or (scenario.planner.name,):
            for controller in config.controllers or (scenario.controller.name,):
                for aircraft in config.aircraft or (scenario.aircraft.name,):
                    for wind in config.winds or (scenario_wind_case(scenario),):
                        for k in range(config.seeds):
                            jobs.append(make_job(scenario, scenario_ref=ref, planner=planner, controller=controller, aircraft=aircraft,
                                                 wind=wind, repetition=k, root_seed=config.root_seed, refine=config.refine,
                                                 monte_carlo=config.monte_carlo))
    return jobs


def _check_names(config: BatchConfig) -> None:
    """Reject planner, controller and aircraft names that the registry does not know, before any job.

    Every problem of the file is reported at once, each with a did-you-mean suggestion.
    """
    problems = []
    for key, kind, listed in (("planners", "planner", config.planners), ("controllers", "controller", config.controllers),
                              ("aircraft", "aircraft", config.aircraft)):
        for name in listed or ():
            problem = registry.check_name(kind, name)
            if problem:
                problems.append(f"{config.source}: [batch] {key}: {problem}")
    if problems:
        raise ConfigError(problems[0], file=config.source, problems=problems)

"""Plan a path for a scenario with IPSO, CPSO, ABC, AFSA or a reference planner: DIR/path.json and DIR/path.png.

The files are one set (:func:`pipeline.cli.args.writes_one_set`): path.png, then path.json (then
report.html and report.json with ``--report``) appear together, or none replaces its earlier copy.
"""

from __future__ import annotations

import argparse
import sys

from pipeline.cli.args import check_names, output_dir, overrides, say_terrain_notes, seed, writes_one_set
from pipeline.cli.export import add_export_option, check_export_args, write_exports
from pipeline.registry import REFINEMENTS
from planners.names import planner_list


def _budget(text: str):
    if text in ("paper", "equal"):
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'paper', 'equal' or a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"budget must be >= 1 evaluation, got {value}")
    return value


def _subtitle(outcome) -> str:
    """The planner's fitness terms, or the refinement's result when the path drawn is the refined one."""
    refinement = outcome.refinement
    if refinement is not None and refinement.converged:
        return (f"refined (NLP): {refinement.length_m:.0f} m, from the planner's {refinement.raw_length_m:.0f} m "
                f"(planner fitness {outcome.result.best_terms['total']:.4g})")
    terms = outcome.result.best_terms
    return (f"fitness {terms['total']:.4g} = length {terms['length']:.4g} + curvature {terms['curvature']:.4g}"
            f" + climb {terms['climb']:.3g} + collision {terms['collision']:.4g}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name (see `flightworthy scenarios`)")
    parser.add_argument(
        "--planner", metavar="NAME", default=None,
        help=f"{planner_list(' | ', ' | ')} | package.module:Name (default: the scenario's [planner] name)",
    )
    parser.add_argument("--seed", type=seed, required=True, help="seed of the planner's random generator")
    parser.add_argument("--out", metavar="DIR", required=True, type=output_dir, help="output folder (created if missing)")
    parser.add_argument(
        "--budget", type=_budget, default=None, metavar="N",
        help="fitness evaluations (equal-evaluations mode), 'paper' (the paper's iteration counts) or 'equal' "
        "(the scenario's [planner] evaluations); default: the scenario's [planner] budget",
    )
    parser.add_argument("--refine", choices=REFINEMENTS, default=None,
                        help="NLP refinement of the planned path (default: the scenario's [planner] refine: "
                        "nlp in aircraft mode, none in paper mode)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    add_export_option(parser)
    parser.add_argument("--report", action="store_true",
                        help="also check the planned path against the airframe's limits: report.json, report.html "
                        "(exit 1 if it is not flyable)")


@writes_one_set
def run(args: argparse.Namespace) -> int:
    from pipeline.config.scenario import PLANNER_SPEC, load_scenario
    from pipeline.planning import plan, write_path_json
    from pipeline.plots.path import write_path_png

    check_names(planner=args.planner)
    check_export_args(args, have_plan=True, have_flight=False)
    if isinstance(args.budget, int):  # the bounds of [planner] evaluations (--budget 1000001 ran)
        overrides(args, PLANNER_SPEC, {"budget": "evaluations"})
    scenario = load_scenario(args.scenario)
    say_terrain_notes(scenario, report=args.report)
    name = args.planner or scenario.planner.name

    def progress(p) -> None:
        if p.iteration % 10 == 0:
            print(f"plan {name}: iteration {p.iteration}, {p.evaluations} evaluations, best {p.best_fitness:.4g}", file=sys.stderr)

    outcome = plan(scenario, planner=args.planner, seed=args.seed, budget=args.budget, callback=None if args.quiet else progress,
                   refine=args.refine)
    result = outcome.result
    flown = outcome.path_to_fly
    terms = result.best_terms
    budget_text = "paper budget" if outcome.budget is None else f"{outcome.budget} evaluations"
    png_file = write_path_png(
        args.out / "path.png", scenario.terrain, flown.samples_m, flown.waypoints_m,
        ceiling_m=scenario.ceiling_m,
        title=f"{scenario.name}: {outcome.planner} path (seed {outcome.seed}, {budget_text}, limits {outcome.limits.mode})",
        subtitle=_subtitle(outcome),
    )
    json_file = write_path_json(args.out, outcome)  # after the figure: path.json is renamed last
    print(f"{outcome.planner}: fitness {terms['total']:.6g} after {result.evaluations} evaluations ({result.wall_time_s:.2f} s, {result.status})")
    if outcome.refinement is not None:
        r = outcome.refinement
        print(f"refinement {outcome.refine_method}: {r.status} ({r.message}); length {r.raw_length_m:.0f} m -> "
              f"{r.length_m:.0f} m ({r.wall_time_s:.2f} s)")
    print(json_file)
    print(png_file)
    if args.export:
        write_exports(args.out, args.export, scenario=scenario, planned_m=flown.samples_m,
                      tolerance_m=args.tolerance_m, rtl=args.rtl)
    if not args.report:
        return 0
    from pipeline.flyability.report import exit_code
    from pipeline.reporting import verdict_lines, write_plan_report

    report = write_plan_report(args.out, scenario, outcome)
    print("\n".join(verdict_lines(report)))
    print(args.out / "report.html")
    return exit_code(report)

"""Command line: `python -m vgpl_edu tour | bench | reproduce <table> | validity | vln-data | where | models-wheel |
site`.

A user's mistake (a bad value, an unwritable folder, a missing file or cluster) is one line,
``error: ...`` naming the problem and the fix, and exit code 2 (README, "Bad input")."""
from __future__ import annotations

import argparse
import json
import sys


def _seed_list(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds takes comma-separated integers, e.g. 1,5,13; got {text!r}") from None


class _Parser(argparse.ArgumentParser):
    """argparse, with a mistake on the command line printed as one line naming the command's --help."""

    def error(self, message: str):
        self.exit(2, f"error: {message} (see `{self.prog} --help`)\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"takes a positive integer; got {text!r}")
    return value


def main(argv: list[str] | None = None) -> int:
    from . import __version__

    parser = _Parser(prog="python -m vgpl_edu", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"vgpl_edu {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_tour = sub.add_parser("tour", help="write pictures of a house, its camera views and a Random-vs-Oracle table")
    p_tour.add_argument("--out", required=True, help="folder for the tour's files")
    p_tour.add_argument("--house", type=int, default=0, help="house seed")
    p_tour.add_argument("--target", default="tv", help="target category for the goal poses")
    p_tour.add_argument("--budget", default=None, help="smoke | lesson | paper | full (default: VGPL_BUDGET or lesson)")
    p_bench = sub.add_parser("bench", help="env steps/s (single and vector envs), camera rays/s and training "
                                           "env-steps/s per agent, beside CartPole-v1")
    p_bench.add_argument("--steps", type=_positive_int, default=50_000, help="steps per env measurement")
    p_bench.add_argument("--no-training", action="store_true", help="skip the training measurements (~2 min)")
    p_bench.add_argument("--json", default=None, help="also write the rows to this JSON file")
    p_rep = sub.add_parser("reproduce", help="re-run one of the dissertation's tables")
    p_rep.add_argument("table", help="table name (see `reproduce list`)")
    p_rep.add_argument("--budget", default=None, help="smoke | lesson | paper | full (default: VGPL_BUDGET or lesson)")
    p_rep.add_argument("--out", default=None,
                       help="folder for <table>.json (default: data/results at paper, data/results/<budget> otherwise)")
    p_rep.add_argument("--executor", default="local", choices=("local", "ray"),
                       help="where the trainings run: local worker processes, or Ray tasks (RAY_ADDRESS or a local "
                            "Ray instance; needs the [ray] extra)")
    p_rep.add_argument("--workers", type=_positive_int, default=None,
                       help="local worker processes / local Ray CPUs (default: one per core, at most 2)")
    p_rep.add_argument("--seeds", type=_seed_list, default=None,
                       help="training seeds, comma-separated (default: the budget's; paper: 1,5,13,45,99)")
    p_rep.add_argument("--models", default=None, choices=("auto", "shipped", "train"),
                       help="where the trained models come from: auto (shipped ones that match this code, else the "
                            "local cache, trained if missing), shipped (the committed models only: nothing trains), "
                            "train (the local cache, trained if missing); default: VGPL_MODELS or auto")
    p_rep.add_argument("--estimate", action="store_true",
                       help="print the table's estimated core-hours at the full budget (from the paper training "
                            "times) instead of running it")
    p_rep.add_argument("--ship", action="store_true",
                       help="afterwards, ship the models the run used to data/models/ (float16, with manifests) and "
                            "write the table as re-tested from them")
    p_val = sub.add_parser("validity", help="the trainer families: check the shipped models against their probes' "
                                            "fingerprints (docs/ARCHITECTURE.md, Validity)")
    p_val.add_argument("--list", action="store_true", help="list the families and their probes' recorded times")
    p_val.add_argument("--tolerance", action="store_true",
                       help="measure what other thread counts, CPU kernels and float64 change in each probe "
                            "(fresh processes; minutes) and write data/models/probe_tolerance.json")
    p_val.add_argument("--stamp", action="store_true",
                       help="maintainers: stamp every shipped manifest with its family's fingerprint at this commit")
    p_val.add_argument("--exact", action="store_true",
                       help="maintainers, after a refactor: re-run the probes whose source moved and require "
                            "fingerprints identical to data/models/probes.json (exit 1 otherwise)")
    p_val.add_argument("--reprobed", action="append", default=None, metavar="FAMILY",
                       help="maintainers, with --stamp: this family's probe changed, not its trainer: re-stamp its "
                            "models whose manifests agree with data/models/probes.json (repeatable)")
    p_val.add_argument("--family", action="append", default=None, help="only this family (repeatable; --tolerance)")
    p_vln = sub.add_parser("vln-data", help="regenerate section 6.1's VLN routes, instructions and vocabulary "
                                            "(data/vln/<budget>/)")
    p_vln.add_argument("--budget", default=None, help="smoke | lesson | paper | full (default: VGPL_BUDGET or lesson)")
    p_vln.add_argument("--out", default=None, help="folder for the JSON files (default: data/vln/<budget>)")
    sub.add_parser("where", help="print where the data, the shipped models, the results and the model cache are "
                                 "(VGPL_DATA, VGPL_CACHE)")
    p_wheel = sub.add_parser("models-wheel", help="maintainers: build the companion wheel vgpl_edu_models (the shipped "
                                                  "models, for an installed vgpl_edu) into a folder")
    p_wheel.add_argument("--out", required=True, help="folder for the .whl")
    p_site = sub.add_parser("site", help="build the course as a browsable site (Sphinx + MyST-NB) from the notebooks "
                                         "executed at a budget, with an API reference from the docstrings")
    p_site.add_argument("--budget", default=None, help="smoke | lesson | paper | full: the notebooks' budget "
                                                       "(default: VGPL_BUDGET or lesson)")
    p_site.add_argument("--out", default=None, help="folder for html/ (the site) and build/ (the executed notebooks, "
                                                    "the Sphinx source; default: data/site/<budget>)")
    p_site.add_argument("--executed", default=None, metavar="DIR",
                        help="build from these executed notebooks instead of executing notebooks/ (the same names)")
    args = parser.parse_args(argv)

    try:
        return _run(parser, args)
    except KeyboardInterrupt:
        print("interrupted: nothing is half-written (results and models are written whole or not at all)",
              file=sys.stderr)
        return 130
    except OSError as err:  # an unwritable folder, a missing file, a cluster that does not answer
        from .paths import os_error_line

        print(f"error: {_one_line(os_error_line(err))}", file=sys.stderr)
        return 2
    except (ValueError, ImportError) as err:  # a bad value, a missing optional extra
        print(f"error: {_one_line(str(err))}", file=sys.stderr)
        return 2


def _one_line(text: str) -> str:
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    if args.command == "where":
        from . import paths

        for name, value in paths.where().items():
            print(f"{name:>19}: {value}")
    elif args.command == "models-wheel":
        from .models_wheel import build_models_wheel

        path = build_models_wheel(args.out)
        print(f"written: {path} ({path.stat().st_size / 2**20:.0f} MiB); install it beside the vgpl_edu wheel "
              f"with `pip install {path.name}`")
    elif args.command == "site":
        from .site import SiteError, build_site

        try:
            result = build_site(args.budget, args.out, args.executed)
        except SiteError as err:  # a notebook that fails, a page or link that does not resolve
            for problem in err.problems:
                print(f"error: {_one_line(problem)}", file=sys.stderr)
            return 1
        warned = ", ".join(f"{n} from the {where}" for where, n in result.warnings.items())
        print(f"built in {result.build_seconds:.0f} s"
              + (f" (after {result.execute_seconds:.0f} s executing the notebooks)" if result.execute_seconds else "")
              + f": {len(result.chapters)} chapters, {result.pages} pages, {result.links} local links, "
              f"{result.images} images, all resolving; Sphinx warnings: {warned} ({result.warnings_file})")
        print(f"the site: {result.index}")
        print(f"open it: python -m http.server -d {result.html_dir} (then http://localhost:8000), "
              f"or the file {result.index} in a browser")
    elif args.command == "tour":
        from .tour import tour

        result = tour(args.out, house_seed=args.house, target=args.target, budget=args.budget)
        for name, path in result["files"].items():
            print(f"{name:>13}: {path}")
        print(f"\n{result['poses']} lattice poses; shortest path to the {result['target']}: "
              f"{result['shortest_path_steps']} steps; the animation: "
              + ", ".join(f"{k} {v} steps" for k, v in result["animation_steps"].items()) + "\n")
        print(result["table"])
    elif args.command == "vln-data":
        from .budget import get_budget
        from .envs.vln_data import save_dataset
        from .experiments.vln import VLNScale

        from . import paths

        budget = get_budget(args.budget)
        folder = paths.check_writable(args.out or paths.OUTPUT_DIR / "vln" / budget, "the dataset's folder",
                                      "give --out a folder you can write to")  # before the routes are built
        for name, path in save_dataset(VLNScale.at(budget), budget, folder).items():
            print(f"{name:>10}: {path} ({path.stat().st_size / 1024:.0f} KiB)")
    elif args.command == "validity":
        from .experiments import families

        if args.reprobed and not args.stamp:
            parser.error("--reprobed goes with --stamp")

        if args.list:
            committed = families.validity.committed_records()
            for f in families.all_families():
                seconds = committed.get(f.id, {}).get("seconds")
                print(f"{f.id:<36} probe {'?' if seconds is None else seconds} s")
        elif args.tolerance:
            report = families.measure_tolerance(args.family)
            print(f"written: {families.TOLERANCE_FILE} (tolerance {report['rtol']:g})")
        elif args.exact:
            return 1 if families.exact_check(args.family) else 0
        elif args.stamp:
            changed = families.stamp_shipped(reprobed=args.reprobed)
            print(f"{changed} manifests stamped; written: {families.validity.COMMITTED_PROBES}")
        else:
            from .paths import shipped_models_missing

            missing = shipped_models_missing()
            if missing:
                raise ValueError(missing)
            stale = 0
            for fid, row in families.check_shipped().items():
                stale += row["stale"]
                print(f"{fid:<36} {row['valid']:>4} valid {row['stale']:>4} stale"
                      + (f"  ({row['why']})" if row["why"] else ""))
            return 1 if stale else 0
    elif args.command == "bench":
        from .bench import format_rows, run

        rows = run(steps=args.steps, training=not args.no_training)
        print(format_rows(rows))
        if args.json:
            from .utils.io import atomic_write_json

            atomic_write_json(args.json, rows)
            print(f"written: {args.json}")
    else:
        from .experiments import EXPERIMENTS, KEYS, RunOptions, load, reproduce, side_by_side

        if args.table == "list":
            for name, module in sorted(EXPERIMENTS.items()):
                print(f"{name:<24} {load(name).DESCRIPTION}")
            return 0
        if args.estimate:
            from .experiments import full_estimate

            est = full_estimate(args.table)
            print(f"{est['table']} at full: {est['trainings']} trainings, about {est['full_core_hours']:,} core-hours "
                  f"({est['paper_core_hours']} at paper; {est['basis']})")
            return 0
        options = RunOptions(args.executor, args.workers, args.seeds, args.models)
        result = reproduce(args.table, args.budget, args.out, options, ship=args.ship)
        module = load(args.table)
        if hasattr(module, "format"):
            print(module.format(result))
            print(f"\nwritten: {result['path']}")
            print(json.dumps(result["provenance"], indent=1))
            return 0
        metrics = [k for k in ("SR", "SPL", "AS", "MS", "AR", "AL") if any(k in r for r in result["rows"])]
        print(side_by_side(result, tuple(metrics)))
        seeded = lambda k: k.endswith(("_ci", "_seeds")) or k == "n_seeds"  # noqa: E731 - in the JSON
        for r in result["rows"]:
            name = f"{r['method']} {r.get('split', '')}".strip()
            if r.get("SR_ci"):
                lo, hi = r["SR_ci"]
                print(f"{name}: SR {r['SR']:.3f}, 95% interval [{lo:.3f}, {hi:.3f}] over {r['n_seeds']} training seeds")
            extras = {k: v for k, v in r.items()
                      if k not in metrics and k not in KEYS and k != "episodes" and not seeded(k)}
            if extras:
                print(f"{name}: {extras}")
        print(f"\nwritten: {result['path']}")
        print(json.dumps(result["provenance"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The ``arcstudy`` command: a thin shell over ``arcstudy.sweep`` and ``arcstudy.report``.

Each command parses its arguments, calls one library function and turns library errors into
``error: <file>: <key path>: <message>`` on stderr with exit status 2 (no traceback). From
``sweep``, exit status 1 means the sweeps ran but some points had a physical outcome other than
"ok" (results), and 3 means some point raised (a bug: status "error", traceback in the manifest).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import click

from arcstudy import __version__

EXIT_FAILED_POINTS = 1
EXIT_USAGE = 2
EXIT_POINT_RAISED = 3
EXIT_INTERRUPTED = 130


class CliError(click.ClickException):
    """A user error: printed as ``error: ...`` lines on stderr, exit status 2."""

    exit_code = EXIT_USAGE

    def __init__(self, lines: str | Sequence[str]):
        self.lines = [lines] if isinstance(lines, str) else list(lines)
        super().__init__("\n".join(self.lines))

    def show(self, file=None) -> None:
        for line in self.lines:
            click.echo(f"error: {line}", err=True)


def _load_all(paths: Sequence[Path], robot_file: Path | None = None, overrides: Sequence[str] = ()) -> list:
    """Every config, validated; CliError listing the errors of all of them if any is invalid."""
    from arcstudy.sweep.compose import load_composed
    from arcstudy.sweep.config import ConfigError

    loaded, errors = [], []
    for path in paths:
        try:
            loaded.append((path, load_composed(path, robot_file=robot_file, overrides=overrides)))
        except ConfigError as exc:
            errors.extend(exc.lines())
    names: dict[str, Path] = {}
    for path, config in loaded:
        if config.name in names:
            errors.append(f"{path}: name: {config.name!r} is also the name of {names[config.name]}; "
                          "both would write to the same folder")
        names.setdefault(config.name, path)
    if errors:
        raise CliError(errors)
    return loaded


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="arcstudy")
def main() -> None:
    """Foot-shape studies of a planar five-link biped with circular-arc feet.

    Configs (YAML) name a study and sweep robot or gait parameters; `sweep` runs them into parquet
    tables under OUT/<name>/, `report` turns result folders into one HTML page.

    Example:

    \b
        arcstudy sweep configs/paper/*.yaml --out out/paper --workers 2
        arcstudy report out/paper/* --html reports/index.html
    """


@main.command()
@click.argument("configs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="Parent folder; each config writes to OUT/<name>/.")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes  [default: run.workers of the config, else 1]")
@click.option("--batch-size", type=click.IntRange(min=1), default=None,
              help="Points per task and per part file  [default: run.batch_size of the config, else automatic]")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
@click.option("--force", is_flag=True, help="Recompute even when OUT/<name>/ holds this config's complete, current "
              "results; overwrite another config's parts or results; resume this config's saved points even if "
              "other code computed them.")
@click.option("--backend", type=click.Choice(["loky", "dask"]), default=None,
              help="Where points run  [default: dask if --scheduler is given, else loky]")
@click.option("--scheduler", metavar="ADDR", default=None, help="dask scheduler address (tcp://host:8786).")
@click.option("--robot", "robot_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A robot file (robots/NAME.yaml) replacing each config's robot: section.")
@click.option("--set", "overrides", metavar="KEY=VALUE", multiple=True,
              help="Set a config value (dotted key, YAML value), e.g. --set robot.torso.mass=20; repeatable. "
                   "Like --robot, part of the resolved config: its hash and provenance.")
def sweep(configs: tuple[Path, ...], out_dir: Path, workers: int | None, batch_size: int | None, quiet: bool,
          force: bool, backend: str | None, scheduler: str | None, robot_file: Path | None = None,
          overrides: tuple[str, ...] = ()) -> None:
    """Run the sweep of each CONFIG; write OUT/<name>/<table>.parquet and manifest.json.

    All configs are validated first: if one is invalid, nothing runs. A folder that already holds
    this config's complete results, computed by the same code (the package's study, model and sweep
    sources) and libraries, is reused, and says so; --force recomputes it. Finished points are saved
    as they come (OUT/<name>/.parts/); after an interruption, the same command resumes where it
    stopped and gives the same table. A folder holding results of a different config, or saved points that
    other code computed (another git commit, edited package sources, another model derivation), is
    refused unless --force; the message names what changed. Prints one line per config.

    Exit status: 0 if every point has status "ok", 1 if some have a physical outcome instead
    (counted per status), 2 on a config or usage error, 3 if some point raised (status "error": a
    bug; the tracebacks are in OUT/<name>/manifest.json).

    Example:

    \b
        arcstudy sweep configs/paper/fig09-stability.yaml --out out/paper --workers 2
        arcstudy sweep configs/paper/*.yaml --robot robots/heavy-torso.yaml --out out/heavy-torso
        arcstudy sweep configs/paper/fig12-energy.yaml --set robot.torso.mass=20 --set gait.step_angle=0.2
    """
    from arcstudy.sweep.runner import SweepError, SweepInterrupted, check_output, run_sweep

    if scheduler and backend == "loky":
        raise CliError("--scheduler needs --backend dask")
    backend = backend or ("dask" if scheduler else "loky")
    loaded = _load_all(configs, robot_file, overrides)
    try:
        for _, config in loaded:
            check_output(config, out_dir, force=force)
    except SweepError as exc:
        raise CliError(str(exc)) from None

    any_failed = any_raised = False
    for _, config in loaded:
        try:
            result = run_sweep(config, out_dir, workers=workers, backend=backend, scheduler=scheduler,
                               progress=not quiet, force=force, batch_size=batch_size)
        except SweepInterrupted as exc:
            click.echo(f"interrupted: {exc.out_dir}: {exc.done} of {exc.total} points saved; "
                       "run the same command again to resume", err=True)
            sys.exit(EXIT_INTERRUPTED)
        except SweepError as exc:
            raise CliError(str(exc)) from None
        any_failed |= not result.ok
        any_raised |= result.errors > 0
        failures = ", ".join(f"{status}: {count}" for status, count in result.failures.items())
        failed = f"{result.failed} failed{f' ({failures})' if failures else ''}"
        if result.reused:
            click.echo(f"{result.name}: reused, config, robot and code unchanged since "
                       f"{result.manifest.get('created', '?')} ({result.points} points, {failed}) -> {result.table_path}")
        else:
            resumed = f" ({result.resumed} resumed)" if result.resumed else ""
            rerun = f" (rerun: {result.rerun_reason})" if result.rerun_reason else ""
            click.echo(f"{result.name}: {result.points} points{resumed}, {failed}, {result.wall_time:.1f} s{rerun} "
                       f"-> {result.table_path}")
        if result.errors:
            click.echo(f"error: {result.name}: {result.errors} point(s) raised (a bug, not a result); "
                       f"tracebacks in {result.manifest_path}", err=True)
    sys.exit(EXIT_POINT_RAISED if any_raised else EXIT_FAILED_POINTS if any_failed else 0)


@main.command()
@click.argument("configs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--robot", "robot_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A robot file (robots/NAME.yaml) replacing each config's robot: section.")
@click.option("--set", "overrides", metavar="KEY=VALUE", multiple=True,
              help="Set a config value (dotted key, YAML value), e.g. --set robot.torso.mass=20; repeatable. "
                   "Like --robot, part of the resolved config: its hash and provenance.")
def validate(configs: tuple[Path, ...], robot_file: Path | None = None, overrides: tuple[str, ...] = ()) -> None:
    """Check each CONFIG (every key and every point of its sweep) without running anything.

    Prints the number of points of each; exit status 2 if any config is invalid, with one
    `error: <file>: <key path>: <message>` line per problem.

    Example:

    \b
        arcstudy validate configs/paper/*.yaml
    """
    for path, config in _load_all(configs, robot_file, overrides):
        axes = " x ".join(f"{key}[{len(values)}]" for key, values in config.sweep.items()) or "no sweep"
        click.echo(f"{path}: ok: {config.name} ({config.study}), {config.num_points} points ({axes})")


@main.command()
@click.option("--output", "-o", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write to this file instead of stdout.")
def schema(output: Path | None) -> None:
    """Print the documented config keys (key path, type, default, range, description with unit).

    Generated from the pydantic models as Markdown; docs/config.md is this output (`make docs`).

    Example:

    \b
        arcstudy schema -o docs/config.md
    """
    from arcstudy.sweep.schema import schema_markdown

    text = schema_markdown()
    if output is None:
        click.echo(text, nl=False)
    else:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text, encoding="utf-8")
        click.echo(f"wrote {output}")


def _info_lines(folder: Path, manifest: dict) -> list[str]:
    counts = manifest.get("status_counts") or {}
    failed = manifest.get("failed") or {}
    versions = manifest.get("versions") or {}
    dirty = {True: " (uncommitted changes)", False: ""}.get(manifest.get("git_dirty"), "")
    n_failed = sum(failed.values())
    lines = [
        ("folder", str(folder)),
        ("name", manifest.get("name")),
        ("study", manifest.get("study")),
        ("points", f"{manifest.get('points')} ({', '.join(f'{k}: {v}' for k, v in counts.items())})"),
        ("failed", f"{n_failed}" + (f" ({', '.join(f'{k}: {v}' for k, v in failed.items())})" if n_failed else "")),
        ("tables", ", ".join(str(v) for v in (manifest.get("tables") or {}).values())),
        ("created", manifest.get("created")),
        ("wall time", f"{manifest.get('wall_time_s')} s on {manifest.get('workers')} worker(s), "
                      f"{manifest.get('backend')}"),
        ("config hash", manifest.get("config_hash")),
        ("commit", f"{manifest.get('git_commit')}{dirty}"),
        ("arcstudy", manifest.get("arcstudy_version")),
        ("versions", ", ".join(f"{k} {v}" for k, v in versions.items())),
        ("solver", json.dumps(manifest.get("solver") or {})),
    ]
    return [f"{key + ':':<13}{value}" for key, value in lines]


@main.command()
@click.argument("directory", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print manifest.json as it is.")
def info(directory: Path, as_json: bool) -> None:
    """Show what a sweep folder holds: name, study, points, failures, versions, commit, config hash.

    Reads DIRECTORY/manifest.json (an unfinished sweep has none: its saved points are counted).

    Example:

    \b
        arcstudy info out/paper/fig08-stability
    """
    from arcstudy.sweep.store import MANIFEST_FILE, PartStore

    manifest_path = directory / MANIFEST_FILE
    if not manifest_path.exists():
        store = PartStore(directory)
        if store.read_identity() is not None:
            raise CliError(f"{directory}: unfinished sweep ({len(store.load_index())} points saved); "
                           "rerun its `arcstudy sweep` command to finish it")
        raise CliError(f"{directory}: no {MANIFEST_FILE} (not a sweep folder)")
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise CliError(f"{manifest_path}: cannot read: {exc}") from None
    if as_json:
        click.echo(json.dumps(manifest, indent=2))
        return
    click.echo("\n".join(_info_lines(directory, manifest)))


@main.command()
@click.argument("directories", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--html", "html_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="The HTML file to write (self-contained, no network needed).")
@click.option("--bench", "bench_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A bench.json from `make bench`: adds a performance section (skipped if absent).")
def report(directories: tuple[Path, ...], html_path: Path, bench_path: Path | None) -> None:
    """Build one HTML report (figures, tables, provenance) from sweep folders.

    Each DIRECTORY is a sweep's OUT/<name>/ folder (with its manifest.json).

    Example:

    \b
        arcstudy report out/paper/* --html reports/index.html --bench reports/bench.json
    """
    import arcstudy.report as report_module

    report_error = getattr(report_module, "ReportError", None) or RuntimeError
    try:
        written = report_module.build_report(list(directories), html_path, bench=bench_path)
    except report_error as exc:
        raise CliError(str(exc)) from None
    click.echo(f"wrote {written or html_path}")


@main.command()
@click.argument("robot_file", type=click.Path(dir_okay=False, path_type=Path))
def robot(robot_file: Path) -> None:
    """Check a robot file: total mass, standing CoM height, leg inertia, pendulum frequency.

    Also lists the keys the file leaves at their defaults, and warns (on stderr, exit status 0)
    about implausible values: a CoM outside its link, a link 10x heavier than the torso. Exit
    status 2 if the file is invalid.

    Example:

    \b
        arcstudy robot robots/heavy-torso.yaml
    """
    from arcstudy.sweep.config import ConfigError
    from arcstudy.sweep.robot_check import check_robot

    try:
        summary = check_robot(robot_file)
    except ConfigError as exc:
        raise CliError(exc.lines()) from None
    click.echo("\n".join(summary.lines()))
    for warning in summary.warnings:
        click.echo(f"warning: {robot_file}: {warning}", err=True)


@main.command()
@click.argument("table", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--point", "-p", type=click.IntRange(min=0), default=0, show_default=True,
              help="Sweep point of the optimum.")
def gait(table: Path, point: int) -> None:
    """Print an optimum of an optimize.parquet as a YAML `gait:` section (issue 11), to paste into
    any config so that another study simulates or sweeps the optimised gait (or name it in a
    config: `gait: {path: {from: TABLE, point: K}}`)."""
    import yaml

    from .studies.optimize_tables import gait_overrides
    from .sweep.config import ConfigError
    from .sweep.gait_source import optimum_row

    try:
        row = optimum_row(table, point, str(table), key="--point")
    except ConfigError as exc:
        raise click.UsageError(str(exc)) from None
    click.echo(f"# optimum of {table}, point {point} (R = {row['radius']:g} m, "
               f"cost of transport {row['cost_of_transport']:.4g})")
    click.echo(yaml.safe_dump({"gait": gait_overrides(row)}, sort_keys=False).rstrip())


if __name__ == "__main__":
    main()

"""The ``arcstudy`` command: a thin shell over ``arcstudy.sweep`` and ``arcstudy.report``.

Each command parses its arguments, calls one library function and turns library errors into one
``error: ...`` line on stderr (no traceback; ``--debug`` shows it) with an exit status that says
what kind of failure it was:

====  ==========================================================================================
0     ok
1     some points are not "ok": a physical outcome (results, in the table)
2     bad config or usage (a key path named), a folder held by another sweep or another config
3     a point raised (a bug: status "error", traceback in the manifest); a report figure raised
4     environment or I/O: disk full, read-only folder, dask scheduler unreachable, store beyond repair
130   interrupted by SIGINT (Ctrl-C); 143 by SIGTERM. Finished points are saved: rerun to resume.
====  ==========================================================================================
"""

from __future__ import annotations

import errno
import json
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

import click

from arcstudy import __version__, print_cold_start

EXIT_FAILED_POINTS = 1
EXIT_USAGE = 2
EXIT_POINT_RAISED = 3
EXIT_ENVIRONMENT = 4
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

#: The exit codes, as ``sweep --help`` and ``report --help`` print them.
EXIT_CODES_HELP = """Exit status:

\b
  0    ok
  1    some points are not "ok": a physical outcome (counted per status; a result)
  2    bad config or usage; the folder is held by another sweep (--wait queues) or another config
  3    some point raised (status "error": a bug; tracebacks in OUT/<name>/manifest.json)
  4    environment or I/O: disk full, read-only folder, dask scheduler unreachable, a store
       beyond repair
  130  interrupted by SIGINT (Ctrl-C), 143 by SIGTERM: the finished points are saved; the same
       command resumes

Each failure is one `error:` line on stderr; --debug adds the traceback."""

_DEBUG = {"on": False}

#: What an OSError's errno means for the user, and what to do.
_IO_HINTS = {
    errno.ENOSPC: "the disk is full; free some space",
    errno.EDQUOT: "the disk quota is exceeded; free some space",
    errno.EROFS: "the file system is read-only; choose another --out",
    errno.EACCES: "permission denied; choose another --out or fix the folder's permissions",
    errno.EPERM: "permission denied; choose another --out or fix the folder's permissions",
}


def _interrupted_exit(signum: int) -> int:
    return EXIT_TERMINATED if signum == signal.SIGTERM else EXIT_INTERRUPTED


def _io_line(exc: OSError, resumable: bool = True, folder: Path | None = None) -> str:
    where = f"{exc.filename}: " if exc.filename else f"{folder}: " if folder else ""
    hint = _IO_HINTS.get(exc.errno, "check the folder and the disk")
    then = ", then rerun the same command to resume" if resumable else ", then rerun"
    return f"{where}{exc.strerror or exc} (errno {exc.errno}): {hint}{then}"


def _fail(code: int, line: str) -> None:
    if _DEBUG["on"]:
        traceback.print_exc()
    click.echo(f"error: {line}", err=True)
    sys.exit(code)


class _Main(click.Group):
    """The command group: a Ctrl-C or SIGTERM anywhere (loading, start-up) is exit 130 / 143 with one
    line, and an unexpected exception one line (exit 3, a bug; 4 for an OSError), not a traceback."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            from arcstudy.sweep.runner import signal_number

            click.echo(f"interrupted: {ctx.invoked_subcommand or 'arcstudy'} stopped before it wrote anything", err=True)
            sys.exit(_interrupted_exit(signal_number(exc)))
        except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit):
            raise
        except OSError as exc:
            _fail(EXIT_ENVIRONMENT, _io_line(exc, resumable=False))
        except Exception as exc:  # noqa: BLE001 -- a bug of arcstudy itself: one line, the traceback on --debug
            _fail(EXIT_POINT_RAISED, f"internal error: {type(exc).__name__}: {exc} (a bug; rerun with --debug "
                                     "for the traceback)")


def _debug_option(function):
    def _set(ctx, param, value):
        if ctx.parent is None:  # the group's option: every command starts from it
            _DEBUG["on"] = bool(value)
        elif value:
            _DEBUG["on"] = True
        return value

    return click.option("--debug", is_flag=True, expose_value=False, callback=_set, is_eager=True,
                        help="On a failure, print the traceback too.")(function)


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
    for path, config in loaded:
        for warning in config.warnings:
            click.echo(f"warning: {path}: {warning}", err=True)
    return loaded


@click.group(cls=_Main, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="arcstudy")
@_debug_option
def main() -> None:
    """Foot-shape studies of a planar five-link biped with circular-arc feet.

    Configs (YAML) name a study and sweep robot or gait parameters; `sweep` runs them into parquet
    tables under OUT/<name>/, `report` turns result folders into one HTML page.

    Example:

    \b
        arcstudy sweep configs/paper/*.yaml configs/beyond-paper/*.yaml --out out/report --workers 2
        arcstudy report out/report/* --html reports/index.html
    """


@main.command(epilog=EXIT_CODES_HELP)
@click.argument("configs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="Parent folder; each config writes to OUT/<name>/.")
@click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
              help="Worker processes  [default: run.workers of the config, else 1]")
@click.option("--batch-size", type=click.IntRange(min=1), default=None,
              help="Points per task and per part file  [default: run.batch_size of the config, else automatic]")
@click.option("--point-timeout", type=click.FloatRange(min=0, min_open=True), default=None, metavar="SECONDS",
              help="Stop a point after this long; it becomes a row of status `timeout` (exit 1)  "
                   "[default: run.point_timeout of the config, 600 s]")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
@click.option("--force", is_flag=True, help="Recompute even when OUT/<name>/ holds this config's complete, current "
              "results; overwrite another config's parts or results; resume this config's saved points even if "
              "other code computed them.")
@click.option("--replace", is_flag=True, help="Where OUT/<name>/ holds another config's results or parts (the config "
              "was edited, or a new version added an option), recompute and replace them instead of refusing "
              "(make report does); a current folder is still reused, and parts of this config by other code "
              "are still refused.")
@click.option("--wait", is_flag=True, help="If another sweep is writing to OUT/<name>/, wait for it to end "
              "(default: refuse, exit 2).")
@click.option("--backend", type=click.Choice(["loky", "dask"]), default=None,
              help="Where points run  [default: dask if --scheduler is given, else loky]")
@click.option("--scheduler", metavar="ADDR", default=None, help="dask scheduler address (tcp://host:8786).")
@click.option("--robot", "robot_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A robot file (robots/NAME.yaml) replacing each config's robot: section.")
@click.option("--set", "overrides", metavar="KEY=VALUE", multiple=True,
              help="Set a config value (dotted key, YAML value), e.g. --set robot.torso.mass=20; repeatable. "
                   "Like --robot, part of the resolved config: its hash and provenance.")
@_debug_option
def sweep(configs: tuple[Path, ...], out_dir: Path, workers: int | None, batch_size: int | None, quiet: bool,
          force: bool, backend: str | None, scheduler: str | None, robot_file: Path | None = None,
          overrides: tuple[str, ...] = (), wait: bool = False, point_timeout: float | None = None,
          replace: bool = False) -> None:
    """Run the sweep of each CONFIG; write OUT/<name>/<table>.parquet and manifest.json.

    All configs are validated first: if one is invalid, nothing runs. A folder that already holds
    this config's complete results, computed by the same code (the package's study, model and sweep
    sources) and libraries, is reused, and says so; --force recomputes it. Finished points are saved
    as they come (OUT/<name>/.parts/); after an interruption (Ctrl-C, SIGTERM, a crash), the same
    command resumes where it stopped and gives the same table. Saved points that are foreign, torn
    or missing are discarded and computed again, one warning line each. One sweep at a time writes
    to a folder: a second is refused (or waits, --wait). A folder holding results of a different
    config, or saved points that other code computed (another git commit, edited package sources,
    another model derivation), is refused unless --force; the message names what changed. Prints
    one line per config.

    Example:

    \b
        arcstudy sweep configs/paper/fig09-stability.yaml --out out/report --workers 2
        arcstudy sweep configs/paper/*.yaml --robot robots/heavy-torso.yaml --out out/heavy-torso
        arcstudy sweep configs/paper/fig12-energy.yaml --set robot.torso.mass=20 --set gait.step_angle=0.2
    """
    if not quiet:
        print_cold_start()  # first: a cold cache's compilation says so as it starts
    from arcstudy.sweep.runner import (
        CodeChangedError,
        EnvironmentFault,
        OutputConflictError,
        SweepError,
        SweepInterrupted,
        check_output,
        code_identity,
        handle_sigterm,
        run_sweep,
    )

    handle_sigterm()
    if scheduler and backend == "loky":
        raise CliError("--scheduler needs --backend dask")
    backend = backend or ("dask" if scheduler else "loky")
    try:
        loaded = _load_all(configs, robot_file, overrides)
        identity = code_identity(with_files=True)  # the code this command runs: git and file hashes once
        forced = {}  # per config: --force, or --replace of another config's folder
        for _, config in loaded:
            try:
                check_output(config, out_dir, force=force, wait=wait, identity=identity)
                forced[config.name] = force
            except OutputConflictError as exc:
                if not replace or isinstance(exc, CodeChangedError):
                    raise
                click.echo(f"{config.name}: {out_dir / config.name} holds another config's results: "
                           "recomputing and replacing them (--replace)", err=True)
                forced[config.name] = True
    except SweepError as exc:
        raise CliError(str(exc)) from None
    except KeyboardInterrupt as exc:
        from arcstudy.sweep.runner import signal_number

        click.echo("interrupted: while loading the configs; no points saved", err=True)
        sys.exit(_interrupted_exit(signal_number(exc)))

    any_failed = any_raised = False
    for _, config in loaded:
        try:
            result = run_sweep(config, out_dir, workers=workers, backend=backend, scheduler=scheduler,
                               progress=not quiet, force=forced[config.name], batch_size=batch_size, wait=wait,
                               point_timeout=point_timeout, identity=identity)
        except SweepInterrupted as exc:
            if exc.complete:
                click.echo(f"interrupted: {exc.done} of {exc.total} points saved in {exc.out_dir}, its table and "
                           "manifest complete; the configs after it did not run", err=True)
            else:
                click.echo(f"interrupted: {exc.done} of {exc.total} points saved in {exc.out_dir}; "
                           "run the same command again to resume", err=True)
            sys.exit(_interrupted_exit(exc.signum))
        except EnvironmentFault as exc:
            _fail(EXIT_ENVIRONMENT, str(exc))
        except SweepError as exc:
            raise CliError(str(exc)) from None
        except OSError as exc:
            _fail(EXIT_ENVIRONMENT, _io_line(exc, folder=out_dir / config.name))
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
        ("reproduces", ", ".join(map(str, (manifest.get("config") or {}).get("reproduces") or [])) or "no paper figure"),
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
        arcstudy info out/report/fig08-stability
    """
    from arcstudy.sweep.store import MANIFEST_FILE, PartStore

    manifest_path = directory / MANIFEST_FILE
    if not manifest_path.exists():
        store = PartStore(directory)
        try:
            unfinished = store.read_identity() is not None
        except ValueError:  # torn: the next sweep discards it, saying so
            unfinished = True
        if unfinished:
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


@main.command(epilog=EXIT_CODES_HELP.replace("some points are not", "(sweep only) some points are not"))
@click.argument("directories", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--html", "html_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="The HTML file to write (self-contained, no network needed).")
@click.option("--bench", "bench_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A bench.json from `make bench`: adds a performance section (skipped if absent).")
@_debug_option
def report(directories: tuple[Path, ...], html_path: Path, bench_path: Path | None) -> None:
    """Build one HTML report (figures, tables, provenance) from sweep folders.

    Each DIRECTORY is a sweep's OUT/<name>/ folder (with its manifest.json). A folder without a
    readable manifest, a table that is missing, empty, unreadable, of another config or of another
    row count than its manifest says, or an --html whose folder's parent does not exist (one
    folder level is created, never a chain): exit 2, naming the file. A figure or caption that raises: exit 3, naming it; no HTML is written then.

    Example:

    \b
        arcstudy report out/report/* --html reports/index.html --bench reports/bench.json
    """
    import arcstudy.report as report_module

    from arcstudy.report.build import FigureError, ReportError

    try:
        written = report_module.build_report(list(directories), html_path, bench=bench_path)
    except FigureError as exc:
        if _DEBUG["on"]:
            click.echo("\n".join(exc.tracebacks), err=True)
        for line in exc.lines:
            click.echo(f"error: {line}", err=True)
        _fail(EXIT_POINT_RAISED, f"{len(exc.lines)} figure(s) raised (a bug); no report written")
    except ReportError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        _fail(EXIT_ENVIRONMENT, _io_line(exc, resumable=False))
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
@click.argument("robot_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--format", "fmt", type=click.Choice(["mjcf", "urdf"]), required=True,
              help="mjcf: MuJoCo's model (loads in the mujoco bindings); urdf: for ROS tools.")
@click.option("--output", "-o", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write to this file instead of stdout.")
def export(robot_file: Path, fmt: str, output: Path | None) -> None:
    """Export a robot file as MJCF or URDF: planar floating base at the hip, hinged hips, sliding
    knees with motors, arc feet as cylinders of radius R (joint conventions: arcstudy.export).

    \b
        arcstudy export robots/paper.yaml --format mjcf -o paper.xml
    """
    from arcstudy.export import export_robot
    from arcstudy.model.params import robot_from_config
    from arcstudy.sweep.compose import read_robot_file
    from arcstudy.sweep.config import ConfigError

    try:
        given, _ = read_robot_file(robot_file)
    except ConfigError as exc:
        raise CliError(exc.lines()) from None
    text = export_robot(robot_from_config(given), fmt, name=robot_file.stem)
    if output is None:
        click.echo(text, nl=False)
    else:
        try:
            output.write_text(text)
        except OSError as exc:
            raise CliError(f"{output}: cannot write: {exc.strerror or exc}") from None
        click.echo(f"wrote {output}", err=True)


@main.command()
@click.argument("table", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--point", "-p", type=click.IntRange(min=0), default=0, show_default=True,
              help="Sweep point of the optimum.")
@click.option("--study", "-s", metavar="KIND", default=None,
              help="The study the sections are for: one that calibrates its torso angle also gets "
                   "`<section>: {calibrate_xi: null}`, to keep the optimum's.")
def gait(table: Path, point: int, study: str | None) -> None:
    """Print an optimum of an optimize.parquet as YAML config sections (`robot:` with the optimum's
    radius and leg length, `gait:`) that reproduce it when pasted into another config, so that
    another study simulates or sweeps the optimised gait (or name it in a config:
    `gait: {path: {from: TABLE, point: K}}`).

    Example: arcstudy gait out/report/radius-choice-paper/optimize.parquet --point 2 --study simulation
    """
    import yaml

    from .sweep.config import ConfigError
    from .sweep.gait_source import optimum_row, pasted_optimum

    try:
        sections = pasted_optimum(table, point, study, shown=str(table))
        row = optimum_row(table, point, str(table), "TABLE", "--point")
    except ConfigError as exc:
        raise CliError(exc.lines()) from None
    click.echo(f"# optimum of {table}, point {point} (R = {row['radius']:g} m, "
               f"cost of transport {row['cost_of_transport']:.4g})")
    if study is None:
        click.echo("# a study that calibrates its torso angle also needs `<its section>: {calibrate_xi: null}` "
                   "to keep the optimum's (or run with --study KIND)")
    click.echo(yaml.safe_dump(sections, sort_keys=False).rstrip())


if __name__ == "__main__":
    main()

"""One self-contained HTML report over result directories.

Flow: manifest.json + tables -> the registered figure functions -> inline SVG -> jinja2 template
(autoescaped) -> one HTML file that needs no network.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import re
import traceback
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
import yaml
from markupsafe import Markup, escape
from matplotlib.figure import Figure

from .. import __version__
from .claims import claims_table
from .findings import RESULT_STATUSES, failure_sentence
from .plotting import figure_style
from .figures import figures_for
from .figures.robot import table01_parameters
from .manifest import ManifestConfigError, typed_config
from .registry import FigureSpec
from .sections import PARTS, placement, unique_titles
from .tables import NoValidPoints

#: Tables up to this size are shown whole; larger ones are summarised.
MAX_FULL_ROWS = 40
MAX_FULL_COLUMNS = 16
HEAD_ROWS = 5


class ReportError(RuntimeError):
    """A result directory cannot be read: no manifest or an unreadable one, a table missing, empty,
    unreadable, of another config or of another row count than the manifest says (exit 2)."""


class FigureError(RuntimeError):
    """Figure or caption functions raised (a bug, exit 3): ``lines`` names each, ``tracebacks`` has
    their tracebacks. No report is written."""

    def __init__(self, lines: list[str], tracebacks: list[str]):
        super().__init__("; ".join(lines))
        self.lines, self.tracebacks = lines, tracebacks


def build_report(result_dirs: Iterable[Path | str] | Path | str, html_path: Path | str, *,
                 title: str = "arcstudy report", bench: Path | str | None = None) -> Path:
    """Write one self-contained HTML report over result directories.

    Parameters
    ----------
    result_dirs : list of path
        Directories written by a sweep, each with a ``manifest.json`` and the table files it names.
        A single path is accepted too.
    html_path : path
        The HTML file to write, atomically. Its folder is created if that folder's parent exists;
        no chain of folders is created.
    title : str
        Page title.
    bench : path, optional
        A ``bench.json`` written by ``make bench``: adds a "Performance" section.

    Returns
    -------
    Path
        ``html_path``.

    Raises
    ------
    ReportError
        A directory has no readable ``manifest.json``; a table it names is missing, empty,
        unreadable, written for another config (its provenance's config hash) or holds another
        number of rows than the manifest records; neither the folder of ``html_path`` nor its parent exists.
    FigureError
        A figure or caption function raised (each is named). Nothing is written.

    Notes
    -----
    Figures are chosen by :func:`arcstudy.report.figures.figures_for`: among the figures of the folder's
    study kind, the paper figures its config reproduces (``reproduces: [fig08]``), else the kind's generic ones.
    Near the top, a "Paper vs arcstudy" table (:func:`arcstudy.report.claims.claims_table`) grades
    each of the paper's claims against the directories given; claims none of them measures say so.
    """
    if isinstance(result_dirs, (str, Path)):
        result_dirs = [result_dirs]
    html_path = Path(html_path)
    if not html_path.parent.is_dir() and not html_path.parent.parent.is_dir():
        raise ReportError(f"{html_path}: neither its folder nor that folder's parent exists (create them first)")
    used_ids: set[str] = set()
    result_dirs = [Path(d) for d in result_dirs]
    loaded = [_read_dir(d) for d in result_dirs]
    # sections in reading order (the paper, then the radius, rough ground, passive walking, the rest),
    # each titled by the question it answers
    places = [placement(manifest) for manifest, _, _ in loaded]
    order = sorted(range(len(loaded)), key=lambda i: (places[i].part, places[i].order, i))
    result_dirs, loaded, places = ([result_dirs[i] for i in order], [loaded[i] for i in order],
                                   [places[i] for i in order])
    data = [(manifest, tables) for manifest, tables, _ in loaded]
    sections = [_section(d, i, used_ids, loaded[i - 1], data) for i, d in enumerate(result_dirs, start=1)]
    titles = unique_titles([p.title for p in places], [s["name"] for s in sections])
    present = sorted({p.part for p in places})
    for section, place, heading in zip(sections, places, titles):
        section.update(title=heading, part=PARTS[place.part], part_number=present.index(place.part) + 1)
    broken = [(f"{s['path']}: {item.title}: {problem}", trace) for s in sections for item in s["figures"]
              for problem, trace in ((item.error, item.error_traceback),
                                     (item.caption_error and f"caption: {item.caption_error}", item.caption_traceback))
              if problem]
    if broken:
        raise FigureError([line for line, _ in broken], [trace for _, trace in broken])
    claims = claims_table([(s.pop("_manifest"), s.pop("_tables")) for s in sections])
    perf = performance_section(Path(bench)) if bench is not None else {}
    from .robots import report_robot

    manifests = [read_manifest(Path(s["path"])) for s in sections]
    robot = report_robot(manifests)  # another robot than the paper's is named, its Table 1 shown on top
    title = robot.title(title)
    html = _environment().get_template("report.html").render(
        performance=dataframe_html(perf["table"]) if perf else None,
        performance_id=_unique_id("performance", used_ids),
        performance_source=perf.get("source", ""),
        performance_date=perf.get("date", ""),
        performance_machine=perf.get("machine", ""),
        performance_commit=perf.get("commit", ""),
        title=title,
        robot_note=robot.note(),
        robot_table=dataframe_html(table01_parameters({}, manifests[0])) if robot.note() else None,
        sections=sections,
        claims=dataframe_html(claims),
        claims_id=_unique_id("paper-vs-arcstudy", used_ids),
        findings=key_findings(sections),
        findings_id=_unique_id("key-findings", used_ids),
        appendix_id=_unique_id("appendix-provenance", used_ids),
        appendix_summary=_code_summary(manifests),
        version=__version__,
        built=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    )
    from ..sweep.store import atomic_write_bytes

    html_path.parent.mkdir(exist_ok=True)  # one level, as `mkdir` would: never a chain of folders
    atomic_write_bytes(html_path, html.encode("utf-8"), make_parents=False)
    return html_path


_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(])")


def key_findings(sections: list[dict]) -> list[dict]:
    """For the summary: the first sentence of every figure's finding, with a link to the figure."""
    found = []
    for section in sections:
        for item in section["figures"]:
            if item.finding:
                found.append({"id": item.id, "title": item.title, "section": section["title"],
                              "text": _SENTENCE_END.split(item.finding.strip(), maxsplit=1)[0]})
    return found


#: The benchmark figures the report shows: (key, what it is, unit).
BENCH_FIGURES = (
    ("real_time_factor", "full-order simulation, simulated s per wall s (R = 0.5, cycle)", "-"),
    ("reference_real_time_factor", "the same with the scipy reference simulator", "-"),
    ("rhs_us", "one closed-loop right-hand side", "µs"),
    ("stability_point_ms", "one stability point (path design + analytic map)", "ms"),
    ("map_speedup_vs_simulation", "simulating one step / one stability point", "-"),
    ("parallel_efficiency_2_workers", "2-worker sweep speed-up / 2", "-"),
    ("sweep_points_per_s", "stability sweep throughput, 1 worker", "points/s"),
    ("grid_4x_time_ratio", "wall time of a 4x grid / base grid", "-"),
    ("derivation_cold_s", "symbolic derivation (after a change of it: python -m arcstudy.model.codegen), fresh process", "s"),
    ("import_warm_s", "loading the model (the committed generated module), fresh process", "s"),
    ("jit_compile_s", "numba compilation of the fast simulator, cold", "s"),
    ("optimize_point_s", "one gait optimisation (R = 0.5, mu = 0.6, one SLSQP start)", "s"),
    ("sweep_simulation_efficiency", "simulation sweep steps/s (1 worker, no recording) / bare simulator's", "-"),
    ("resume_overhead", "resuming a >= 20 s sweep interrupted half-way / clean time of the points left", "-"),
    ("resume_fixed_cost_s", "what that resume costs beyond its share of the clean run", "s"),
    ("peak_rss_mb_mc_1k", "peak memory of a Monte Carlo sweep of 10^3 short walks", "MB"),
    ("peak_rss_mb_mc_10k", "peak memory of a Monte Carlo sweep of 10^4 short walks", "MB"),
    ("mc_runs_per_s", "Monte Carlo walks of 100 steps per second, 1 worker", "walks/s"),
    ("peer_ratio_simulation", "fast simulator / scipy reference simulator, same run", "-"),
    ("stability_point_ms_batched", "one stability point in a batch of 2000 (stability_batch)", "ms"),
    ("stability_point_ms_sweep_batched", "one stability point in a batched sweep (stability: {batched: true}), "
                                         "1 worker, everything included", "ms"),
)


def performance_section(path: Path) -> dict:
    """The report's performance table from ``bench.json`` ({} when the file is absent)."""
    if not path.exists():
        return {}
    data = json.loads(path.read_text(encoding="utf-8"))
    targets, met = data.get("targets", {}), data.get("targets_met", {})
    rows = []
    for key, what, unit in BENCH_FIGURES:
        if key not in data:
            continue
        value = data[key]
        rows.append({"figure": key, "what": what, "measured": f"{value:.4g} {unit}".replace(" -", ""),
                     "target": targets.get(key, "—"),
                     "met": {True: "yes", False: "no"}.get(met.get(key), "—")})
    machine = data.get("machine", {})
    return {"table": pd.DataFrame(rows), "source": str(path), "date": machine.get("date", "?"),
            "machine": bench_machine(machine), "commit": bench_commit(machine)}


def bench_machine(machine: Mapping) -> str:
    """``"AMD EPYC (host vm), 2 cores, Linux-6.18-x86_64, Python 3.11.7, load 0.95"`` from bench.json's
    ``machine`` record (fields a bench.json of before this record had are left out)."""
    cpu = machine.get("cpu_model") or machine.get("cpu") or "an unnamed CPU"
    host = f" (host {machine['host']})" if machine.get("host") else ""
    parts = [f"{cpu}{host}", f"{machine.get('cpu_count', '?')} cores"]
    if machine.get("platform"):
        parts.append(str(machine["platform"]))
    parts.append(f"Python {machine.get('python', '?')}")
    if machine.get("load_average_1min") is not None:
        parts.append(f"load average {machine['load_average_1min']} when it started")
    return ", ".join(parts)


def bench_commit(machine: Mapping) -> str:
    """Which code the bench measured: ``"commit 4984759f9e78"`` (``" with uncommitted changes"``)."""
    commit = machine.get("git_commit")
    if not commit:
        return "a commit it did not record"
    return f"commit {str(commit)[:12]}" + (" with uncommitted changes" if machine.get("git_dirty") else "")


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("arcstudy.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


# --------------------------------------------------------------------------------------------------
# reading a result directory

def read_manifest(result_dir: Path) -> dict:
    """The parsed ``manifest.json`` of a result directory."""
    path = result_dir / "manifest.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{result_dir}: no manifest.json (is this a result directory?)") from None
    except (OSError, json.JSONDecodeError) as error:
        raise ReportError(f"{path}: cannot read the manifest: {error}") from error


def read_tables(result_dir: Path, manifest: Mapping) -> tuple[dict[str, pd.DataFrame], dict[str, str]]:
    """Tables named in the manifest (and, for the report's template, an empty dict of errors).

    ReportError, naming the file, if a table is missing, empty, unreadable, carries the provenance
    of another config than the manifest's, or holds another number of rows than the manifest's
    ``rows`` (sweeps record it) says.
    """
    import pyarrow.parquet as pq

    tables = {}
    counts = manifest.get("rows") or {}
    for name, file_name in (manifest.get("tables") or {}).items():
        path = result_dir / str(file_name)
        try:
            if path.stat().st_size == 0:
                raise ReportError(f"{path}: empty file (the sweep did not finish writing it?); rerun the sweep")
            metadata = pq.read_schema(path).metadata or {}
            tables[name] = pd.read_parquet(path)
        except FileNotFoundError:
            raise ReportError(f"{path}: missing (named by {result_dir / 'manifest.json'}); rerun the sweep") from None
        except ReportError:
            raise
        except Exception as error:  # noqa: BLE001 -- whatever pyarrow raises for a corrupt file
            raise ReportError(f"{path}: cannot read it ({type(error).__name__}: {error}); rerun the sweep") from None
        provenance = metadata.get(b"arcstudy")
        if provenance is None and manifest.get("config_hash") is not None:
            raise ReportError(f"{path}: no arcstudy provenance in its metadata, so no sweep of this config wrote "
                              "it (a foreign file); rerun the sweep")
        if provenance is not None and manifest.get("config_hash") is not None:
            try:
                digest = json.loads(provenance).get("config_hash")
            except (ValueError, AttributeError):
                digest = None
            if digest != manifest["config_hash"]:
                raise ReportError(f"{path}: written for another config (hash {str(digest)[:12]}, the manifest's "
                                  f"{str(manifest['config_hash'])[:12]}); rerun the sweep")
        if name in counts and counts[name] != len(tables[name]):
            raise ReportError(f"{path}: {len(tables[name])} rows, the manifest records {counts[name]}; "
                              "rerun the sweep")
    return tables, {}


# --------------------------------------------------------------------------------------------------
# one result directory -> one section

@dataclass
class _Item:
    id: str
    title: str
    shows: str = ""
    paper: str = ""
    finding: str = ""
    failures: str = ""
    svg: Markup | None = None
    table: Markup | None = None
    error: str = ""
    caption_error: str = ""
    error_traceback: str = ""
    caption_traceback: str = ""


def _read_dir(result_dir: Path) -> tuple[dict, dict, dict]:
    """(manifest, tables, table errors) of one result directory; ReportError if its config does not
    validate (the figures read it typed, :mod:`.manifest`)."""
    manifest = read_manifest(result_dir)
    try:
        typed_config(manifest)
    except ManifestConfigError as error:
        raise ReportError(f"{result_dir / 'manifest.json'}: its config does not validate ({error}); "
                          "rerun the sweep") from None
    return (manifest, *read_tables(result_dir, manifest))


def _section(result_dir: Path, index: int, used_ids: set[str], loaded: tuple | None = None,
             data: Sequence = ()) -> dict:
    """One folder's section; ``data``: every folder's ``(manifest, tables)``, for the figures that
    read other folders (``FigureSpec.reads``)."""
    manifest, tables, table_errors = loaded if loaded is not None else _read_dir(result_dir)
    name = str(manifest.get("name") or result_dir.name)
    section_id = _unique_id(f"d{index}-{_slug(name)}", used_ids)
    notes = []
    specs = figures_for(manifest)
    if not specs:
        notes.append(f"No figure is registered for config “{name}” or study “{manifest.get('study')}”; "
                     "the tables and provenance follow.")
    items = [_figure_item(spec, tables, manifest, f"{section_id}-{spec.slug}", used_ids, _failures(spec, tables, manifest),
                          [(m, t) for m, t in data if m is not manifest and str(m.get("study", "")) in spec.reads])
             for spec in specs]
    table_sections = [_table_section(t, tables.get(t), manifest, table_errors.get(t),
                                     _unique_id(f"{section_id}-table-{_slug(t)}", used_ids))
                      for t in (manifest.get("tables") or {})]
    return {
        "id": section_id,
        "title": name,
        "name": name,
        "study": str(manifest.get("study", "—")),
        "path": str(result_dir),
        "notes": notes,
        "figures": items,
        "tables": table_sections,
        "provenance_id": _unique_id(f"{section_id}-provenance", used_ids),
        "provenance": _provenance(manifest),
        "versions": _versions_table(manifest.get("versions")),
        "config": _config_text(manifest.get("config")),
        # read once here, for the claims table; removed before rendering
        "_manifest": manifest,
        "_tables": tables,
    }


def _failures(spec: FigureSpec, tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """The failed points of the tables, less those whose outcome the figure expects (``spec.expected``)
    and the rows whose status is the table's result (``findings.RESULT_STATUSES``)."""
    expected = set(spec.expected(tables, manifest)) if spec.expected is not None else set()
    shown = {name: t[~t["point"].isin(expected)] if expected and "point" in t else t for name, t in tables.items()}
    shown = {name: t[~t["status"].astype(str).isin(RESULT_STATUSES[name])]
             if name in RESULT_STATUSES and "status" in t else t for name, t in shown.items()}
    return " ".join(s for s in (failure_sentence(t) for t in shown.values()) if s)


def _figure_item(spec: FigureSpec, tables: Mapping[str, pd.DataFrame], manifest: Mapping,
                 item_id: str, used_ids: set[str], failures: str, others: Sequence = ()) -> _Item:
    item = _Item(id=_unique_id(item_id, used_ids), title=spec.title, shows=spec.shows,
                 paper=spec.paper, failures=failures)
    extra = {"others": others} if spec.reads else {}
    try:
        with figure_style():
            drawn = spec.draw(tables, manifest, **extra)
            if isinstance(drawn, Figure):
                item.svg = figure_to_svg(drawn, id_prefix=item.id, label=spec.title)
            elif isinstance(drawn, pd.DataFrame):
                item.table = dataframe_html(drawn)
            else:
                raise TypeError(f"{spec.draw.__name__} returned {type(drawn).__name__}, "
                                "not a Figure or DataFrame")
    except Exception as error:  # noqa: BLE001 -- collected: build_report names every broken figure
        item.error = f"{type(error).__name__}: {error}"
        item.error_traceback = traceback.format_exc()
    if spec.caption is not None:
        try:
            item.finding = spec.caption(tables, manifest, **extra)
        except NoValidPoints:
            item.finding = "No valid points."
        except Exception as error:  # noqa: BLE001 -- collected, as a figure's
            item.caption_error = f"{type(error).__name__}: {error}"
            item.caption_traceback = traceback.format_exc()
    return item


# --------------------------------------------------------------------------------------------------
# figures -> inline SVG

_SVG_ID = re.compile(r'(\bid="|href="#|url\(#)([^")]+)')


def figure_to_svg(fig: Figure, *, id_prefix: str = "", label: str = "") -> Markup:
    """A matplotlib Figure as an inline ``<svg>`` element (no XML prolog, no metadata block).

    Element ids are prefixed with ``id_prefix`` so that several figures in one page never share an
    id (matplotlib names clip paths and glyphs by content hash, which repeats across figures).
    """
    buffer = io.StringIO()
    with figure_style():
        fig.savefig(buffer, format="svg", metadata={"Date": None})
    svg = buffer.getvalue()
    svg = svg[svg.index("<svg"):]
    svg = re.sub(r"<metadata>.*?</metadata>\s*", "", svg, flags=re.DOTALL)
    # matplotlib's stylesheet says "*{...}"; inline in a page that would select every element.
    svg = svg.replace("<style type=\"text/css\">*{", "<style type=\"text/css\">svg *{")
    if id_prefix:
        ids = set(re.findall(r'\bid="([^"]+)"', svg))
        svg = _SVG_ID.sub(lambda m: m[1] + f"{id_prefix}-{m[2]}" if m[2] in ids else m[0], svg)
    if label:
        svg = svg.replace("<svg ", f'<svg role="img" aria-label="{escape(label)}" ', 1)
    return Markup(svg.strip())


# --------------------------------------------------------------------------------------------------
# tables -> HTML

def _float(value: float) -> str:
    return f"{value:.6g}"


def dataframe_html(frame: pd.DataFrame, *, index: bool = False) -> Markup:
    """A DataFrame as an HTML table; cell and header text are escaped by pandas."""
    with pd.option_context("display.max_colwidth", 80):
        html = frame.to_html(index=index, escape=True, na_rep="—", float_format=_float,
                             border=0, classes="data", justify="center")
    return Markup(html)


def summarise_table(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per column: type, valid values, and min / median / max or the commonest values."""
    rows = []
    for name in frame.columns:
        values = frame[name]
        row = {"column": str(name), "type": str(values.dtype), "valid": int(values.notna().sum())}
        if pd.api.types.is_numeric_dtype(values) and not pd.api.types.is_bool_dtype(values):
            finite = values[np.isfinite(values.astype(float))]
            row.update(min=finite.min() if len(finite) else np.nan,
                       median=finite.median() if len(finite) else np.nan,
                       max=finite.max() if len(finite) else np.nan, values="")
        else:
            text = values[values.notna()].astype(str)
            counts = text.where(text.str.strip() != "", "(empty)").value_counts()
            shown = ", ".join(f"{k} ({v})" for k, v in counts.head(4).items())
            more = f", … {len(counts) - 4} more" if len(counts) > 4 else ""
            row.update(min=np.nan, median=np.nan, max=np.nan, values=shown + more)
        rows.append(row)
    return pd.DataFrame(rows, columns=["column", "type", "valid", "min", "median", "max", "values"])


def _table_section(name: str, frame: pd.DataFrame | None, manifest: Mapping, error: str | None,
                   table_id: str) -> dict:
    file_name = str((manifest.get("tables") or {}).get(name, ""))
    section = {"id": table_id, "name": name, "file": file_name, "error": error or ""}
    if frame is None:
        section["error"] = section["error"] or "table not found"
        return section
    section.update(rows=len(frame), columns=len(frame.columns))
    if len(frame) <= MAX_FULL_ROWS and len(frame.columns) <= MAX_FULL_COLUMNS:
        section.update(summarised=False, html=dataframe_html(frame))
    else:
        section.update(summarised=True, head_rows=min(HEAD_ROWS, len(frame)),
                       summary=dataframe_html(summarise_table(frame)),
                       head=dataframe_html(frame.head(HEAD_ROWS)))
    return section


# --------------------------------------------------------------------------------------------------
# provenance

def _provenance(manifest: Mapping) -> list[tuple[str, str]]:
    from .robots import robot_provenance

    failed = manifest.get("failed") or {}
    n_failed = sum(int(v) for v in failed.values()) if isinstance(failed, Mapping) else 0
    failed_text = (", ".join(f"{k}: {v}" for k, v in failed.items()) if n_failed else "none")
    fields = [
        ("name", manifest.get("name")),
        ("study", manifest.get("study")),
        ("config hash", manifest.get("config_hash")),
        ("arcstudy version", manifest.get("arcstudy_version")),
        ("git commit", _commit(manifest)),
        ("points", manifest.get("points")),
        ("failed points", f"{n_failed} ({failed_text})" if n_failed else "none"),
        ("wall time", _duration(manifest.get("wall_time_s"))),
        ("created", manifest.get("created")),
        ("solver", _inline(manifest.get("solver"))),
        ("robot", robot_provenance(manifest) or "the paper's (Table 1)"),
    ]
    return [(k, "—" if v is None or v == "" else str(v)) for k, v in fields]


def _code_summary(manifests: Sequence[Mapping]) -> str:
    """One sentence on the code behind every directory: ``"All 16 were computed by arcstudy 0.1.0 at
    commit 4984759f9e78."``, or the commits they span."""
    def commit(m: Mapping) -> str:
        value = m.get("git_commit")
        if not value:
            return "an unrecorded commit"
        return str(value)[:12] + (" (uncommitted changes in the tree)" if m.get("git_dirty") else "")

    codes = sorted({(str(m.get("arcstudy_version")), commit(m)) for m in manifests})
    if not codes:
        return ""
    if len(codes) == 1:
        version, commit = codes[0]
        return f"All {len(manifests)} were computed by arcstudy {version} at commit {commit}."
    return (f"They were computed by {len(codes)} versions of the code: "
            + "; ".join(f"arcstudy {v} at commit {c}" for v, c in codes) + ".")


def _commit(manifest: Mapping) -> str | None:
    commit = manifest.get("git_commit")
    dirty = manifest.get("git_dirty")
    if commit is None:
        return None
    return f"{commit} (uncommitted changes in the tree)" if dirty else str(commit)


def _inline(settings) -> str | None:
    """``{"rtol": 1e-9, "method": "LSODA"}`` -> ``"rtol = 1e-09, method = LSODA"``."""
    if isinstance(settings, Mapping):
        return ", ".join(f"{k} = {v}" for k, v in settings.items()) or None
    return None if settings is None else str(settings)


def _duration(seconds) -> str | None:
    try:
        seconds = float(seconds)
    except (TypeError, ValueError):
        return None
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(seconds, 60)
    if minutes < 60:
        return f"{int(minutes)} min {rest:.0f} s"
    hours, minutes = divmod(minutes, 60)
    return f"{int(hours)} h {int(minutes)} min"


def _versions_table(versions) -> Markup | None:
    if not isinstance(versions, Mapping) or not versions:
        return None
    frame = pd.DataFrame({"library": list(map(str, versions)), "version": list(map(str, versions.values()))})
    return dataframe_html(frame)


def _config_text(config) -> str:
    if not config:
        return ""
    try:
        return yaml.safe_dump(config, sort_keys=False, allow_unicode=True, default_flow_style=None)
    except yaml.YAMLError:
        return json.dumps(config, indent=2, default=str)


# --------------------------------------------------------------------------------------------------
# ids

def _slug(text: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-")
    return slug or "x"


def _unique_id(candidate: str, used: set[str]) -> str:
    unique, n = candidate, 2
    while unique in used:
        unique, n = f"{candidate}-{n}", n + 1
    used.add(unique)
    return unique

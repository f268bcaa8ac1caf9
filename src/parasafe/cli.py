"""The ``parasafe`` command line."""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import sys
from collections.abc import Collection, Iterable
from dataclasses import asdict
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from . import __version__
from .errors import InputError, ParasafeError

app = typer.Typer(add_completion=False, no_args_is_help=True)  # its help: the callback's docstring
# wide enough for the result tables also when the output is not a terminal (CI logs, pipes)
console = Console(width=None if sys.stdout.isatty() else 150)
err_console = Console(stderr=True, width=None if sys.stderr.isatty() else 150)


STRATEGY_KEY = "controller.reaction.strategy"  # what --strategy overrides
# what a user's bad input or a missing/unwritable file raises; anything else is a bug and keeps its traceback
EXPECTED_ERRORS = (ParasafeError, FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError)


# options and arguments several commands share
Scenario = Annotated[str, typer.Argument(help="scenario file, or the name of a shipped scenario")]
Scenarios = Annotated[
    list[str],
    typer.Argument(metavar="SCENARIO...", help="scenario files, folders of them, or names of shipped scenarios"),
]
Model = Annotated[Path | None, typer.Option(help="classifier model directory for strategy auto")]
Strategy = Annotated[str | None, typer.Option(help="override the scenario's controller.reaction.strategy")]
Workers = Annotated[int | None, typer.Option(min=1, help="parallel workers (default: all cores)")]
Workers8 = Annotated[int | None, typer.Option(min=1, help="parallel workers (default: all cores, at most 8)")]
Sets = Annotated[
    list[str],
    typer.Option(
        "--set",
        help="KEY=VALUE: a scenario key set in every run (repeat; the value as TOML), e.g. "
        "controller.reaction.brake_back=false",
    ),
]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"parasafe {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version and exit"
    ),
):
    """Safe collision and clamping reaction for parallel robots, on a MuJoCo twin of the 3-RRR bench."""


def _print_error(exc: Exception) -> None:
    # escape: a value such as "[name]" in the message is text, not Rich markup
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)


def _friendly(fn):
    """Bad input ends with a one-line error and exit status 2, not a traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except EXPECTED_ERRORS as exc:
            _print_error(exc)
            raise typer.Exit(code=2) from None

    return wrapper


def _command(name: str | None = None, group: typer.Typer = app):
    """Register a command (on ``group``), every one _friendly."""
    return lambda fn: group.command(name)(_friendly(fn))


def _setup_logging(verbose: bool) -> None:
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )


def _fmt(v, digits=1):
    """A table cell: "-" for nothing, yes or no, a float to ``digits`` decimals."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _each(values: Iterable[float], digits: int) -> str:
    """A vector's components (per axis, per chain), comma-separated."""
    return ", ".join(f"{v:.{digits}f}" for v in values)


def _percent(share: float | None) -> str:
    return "-" if share is None else f"{100 * share:.1f} %"


def _table(
    title: str,
    columns: Iterable[str],
    rows: Iterable[Iterable[str]],
    *,
    right: Collection[str] = (),
    caption: str | None = None,
    fold: bool = False,
) -> Table:
    """A table of text cells; the columns named in ``right`` (figures) right-justified, ``fold``: long
    cells wrap instead of being cut."""
    t = Table(title=title, caption=caption)
    for c in columns:
        t.add_column(c, justify="right" if c in right else "left", overflow="fold" if fold else "ellipsis")
    for row in rows:
        t.add_row(*row)
    return t


def quantities(title: str, rows: Iterable[tuple[str, str]]) -> Table:
    """A table of quantities and their values."""
    return _table(title, ("quantity", "value"), rows, right=("value",))


RESULT_COLUMNS = (
    "scenario",
    "reaction",
    "detected",
    "detection delay ms",
    "max force N",
    "reaction to release ms",
    "released",
    "pressed harder",
    "on the person at the end N",
    "zero-g",
    "ISO/TS 15066",
    "fault",
)


def results_table(rows: list, title: str) -> Table:
    """A row per run (its RunMetrics)."""
    cells = (
        (
            m.scenario,
            m.reaction,
            _fmt(m.detected),
            _fmt(m.detection_delay_ms, 0),
            _fmt(m.max_contact_force_N),
            _fmt(m.reaction_to_release_ms, 0),
            _fmt(m.released) if m.contact_start_s is not None else "-",
            _fmt(m.pressed_harder),
            _fmt(m.force_on_person_at_end_N),
            _fmt(m.zero_g_triggered),
            "-" if m.iso_ts_15066 is None else m.iso_ts_15066.status,
            m.fault or "",
        )
        for m in rows
    )
    right = [c for c in RESULT_COLUMNS if "ms" in c or " N" in c]
    return _table(title, RESULT_COLUMNS, cells, right=right, fold=True)


@_command()
def demo(
    out: Path = typer.Option(Path("out/demo"), help="output directory"),
    model: Path | None = typer.Option(None, help="classifier model directory (default: shipped)"),
    workers: Workers = None,
    verbose: bool = False,
):
    """Free motion at 0.4 m/s, a platform collision at 0.25 m/s (no reaction, zero-g, retraction) and a
    clamping at 0.05 m/s (parasafe's default next to the paper's zero-g, retraction, structure opening,
    both): table and plots."""
    _setup_logging(verbose)
    from .experiments.demo import run_demo

    results = run_demo(out, model, workers)
    free = results[0][1].metrics
    console.print(
        f"free motion at 0.4 m/s: max tracking error {free.max_tracking_error_mm:.2f} mm, "
        f"max loop-closure error {free.max_loop_closure_error_mm * 1e3:.3f} um, "
        f"false detections: {'yes' if free.detected else 'none'}"
    )
    console.print(results_table([r.metrics for _, r in results[1:]], "reactions on the twin"))
    console.print(f"plots and logs in {out}/ (platform_collision.png, clamping.png, */contact.png)")


def _key_values(items: list[str]) -> tuple:
    from .experiments.scenario import key_values  # on use: the CLI starts without the scenario layer

    return key_values(items)


def _load(names: list[str], strategy: str | None, preset: str | None, sets: list[str]):
    """The scenarios, with the preset, then --strategy, then the --set keys (KEY=VALUE) on top."""
    from .experiments.presets import with_preset
    from .experiments.scenario import load_scenario, scenario_files

    changes = ({STRATEGY_KEY: strategy} if strategy is not None else {}) | dict(_key_values(sets))
    scs = [load_scenario(f) for f in scenario_files(names)]
    if preset is not None:
        scs = [with_preset(sc, preset) for sc in scs]
    return [sc.replace(changes) for sc in scs] if changes else scs


def _load_one(name: str, strategy: str | None):
    """One scenario file or shipped name, with --strategy on top."""
    from .experiments.scenario import load_scenario

    sc = load_scenario(name)
    return sc if strategy is None else sc.replace({STRATEGY_KEY: strategy})


def _check_duration(duration: float | None) -> None:
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be > 0 s, got {duration}")


@_command("run")
def run_cmd(
    scenarios: Scenarios,
    out: Path | None = typer.Option(
        None, help="output directory (one scenario: default out/<name>; several: each in DIR/<name>/, default out/)"
    ),
    model: Model = None,
    strategy: Strategy = None,
    preset: str | None = typer.Option(
        None, help="run with a named configuration: paper (the IROS 2023 controller; experiments.presets)"
    ),
    workers: int | None = typer.Option(None, min=1, help="parallel workers for several scenarios (default: all cores)"),
    bridge: bool = typer.Option(
        False, "--bridge", help="twin server and controller as two processes at wall-clock time (docs/protocol.md)"
    ),
    fault: list[str] = typer.Option(
        [],
        "--fault",
        help="with --bridge: inject loss=10%, delay=2, duplicate=1%, reorder=1%, corrupt=1%, "
        "kill-controller=T or kill-twin=T (s); KIND:measurements=... or KIND:commands=... for one direction",
    ),
    cpu: int = typer.Option(-1, help="with --bridge: pin the controller's real-time loop to this CPU (-1: any)"),
    duration: float | None = typer.Option(
        None, help="with --bridge: run this many s (default: the scenario's; beyond its motion the robot holds)"
    ),
    stand_in: bool = typer.Option(
        False, "--stand-in", help="with --bridge: the joint-PD stand-in cycle (C++) instead of the controller"
    ),
    sets: Sets = [],  # noqa: B006 (Typer reads the default, never mutates it)
    verbose: bool = False,
):
    """Run scenarios on the twin; each writes metrics.json, log.npz and contact.png, several also a
    summary.csv. Every scenario is checked before the first one runs. With --bridge: one scenario,
    the twin and the controller in two processes, plus bridge.json (deadline and packet statistics)."""
    _setup_logging(verbose)
    if bridge or fault or stand_in:
        _not_with_bridge(model=model, strategy=strategy, preset=preset, workers=workers, set=sets or None)
        _run_bridged(scenarios, out, fault, cpu, duration, stand_in)
        return
    scs = _load(scenarios, strategy, preset, sets)
    if len(scs) == 1:
        _run_one(scs[0], out, model)
    else:
        _run_many(scs, out, model, workers)


def _run_one(sc, out: Path | None, model: Path | None) -> None:
    from .experiments.run import run, write

    res = run(sc, model_dir=model)
    out = out or Path("out") / sc.name
    write(res, out)
    console.print(results_table([res.metrics], sc.name))
    console.print(f"wrote {out}/metrics.json, log.npz, contact.png")


def _run_many(scs: list, out: Path | None, model: Path | None, workers: int | None) -> None:
    from .experiments.batch import run_batch
    from .experiments.build import build
    from .experiments.metrics import RunMetrics

    for sc in scs:  # reject a bad one before any runs
        build(sc, model_dir=model, warn=False)
    out = out or Path("out")
    rows = run_batch(scs, out, model, workers)
    files = [Path(r["out"]) / "metrics.json" for r in rows]
    metrics = [RunMetrics.from_json(json.loads(f.read_text()), str(f)) for f in files]
    console.print(results_table(metrics, f"{len(rows)} runs"))
    console.print(f"wrote {len(rows)} run directories and {out}/summary.csv")


def _not_with_bridge(**options) -> None:
    given = [f"--{k}" for k, v in options.items() if v is not None]
    if given:
        raise InputError(f"{', '.join(given)}: not with --bridge (both processes read the scenario file as it is)")


def _run_bridged(
    scenarios: list[str], out: Path | None, fault: list[str], cpu: int, duration: float | None, stand_in: bool
) -> None:
    from .bridge.control import check_cpu
    from .experiments.bridged import faults_from, run_bridged
    from .experiments.scenario import load_scenario

    if len(scenarios) != 1:
        raise InputError(f"--bridge runs one scenario, got {len(scenarios)}")
    check_cpu(cpu)
    faults = faults_from(fault)
    _check_duration(duration)
    sc = load_scenario(scenarios[0])
    out = out or Path("out") / f"{sc.name}_bridge"
    res, b = run_bridged(sc, out, faults, cpu, duration=duration, stand_in=stand_in)
    console.print(results_table([res.metrics], f"{sc.name} (bridge)"))
    console.print(bridge_table(b))
    console.print(f"wrote {out}/metrics.json, log.npz, contact.png, bridge.json")


PERCENTILES = ("median", "p99", "p99.9", "max")


def _percentiles(d: dict | None) -> str:
    """median / p99 / p99.9 / max, or one "-" when no cycle gave them."""
    if not d or d.get("median") is None:
        return "-"
    return " / ".join(_fmt(d[k]) for k in PERCENTILES)


def _deadline_rows(b: dict) -> list[tuple[str, str]]:
    """The controller loop's rows of a bridge.json (run --bridge, soak --bridge)."""
    return [
        ("controller cycles (fresh measurements)", _fmt(b["cycles"])),
        (
            "missed deadlines (fraction, longest run)",
            f"{_fmt(b['missed_deadlines'])} ({_fmt(b['missed_deadlines_fraction'], 5)}, "
            f"{_fmt(b['max_consecutive_missed'])})",
        ),
        ("cycle start jitter median / p99 / p99.9 / max (us)", _percentiles(b["jitter_us"])),
        ("compute median / p99 / p99.9 / max (us)", _percentiles(b["compute_us"])),
    ]


def _packets_row(b: dict) -> tuple[str, str]:
    counts = " / ".join(_fmt(b["packets"][k]) for k in ("lost", "late", "duplicated", "reordered", "corrupt"))
    return ("packets lost / late / duplicated / reordered / corrupt", counts)


def bridge_table(b: dict) -> Table:
    rows = [
        *_deadline_rows(b),
        ("twin send to controller start (us)", _percentiles(b["latency_us"])),
        _packets_row(b),
        ("watchdog events", ", ".join(f"{e['event']} at {e['t']:.3f} s" for e in b["watchdog_events"]) or "none"),
        ("twin loop jitter median / p99 / p99.9 / max (us)", _percentiles(b["twin"]["jitter_us"])),
        ("real-time set-up: controller / twin", f"{_rt(b['controller'])} / {_rt(b['twin'])}"),
    ]
    return quantities("bridge: the controller's real-time loop and the packets", rows)


def _rt(side: dict | None) -> str:
    """How a bridge process's loop was scheduled: SCHED_FIFO (and memory locked), or its warning."""
    if not side:
        return "-"
    rt = side["realtime"]
    if rt["warning"]:
        return rt["warning"]
    return ("SCHED_FIFO" if rt["fifo"] else "normal") + (", memory locked" if rt["locked"] else "")


@_command("serve-twin")
def serve_twin(
    scenario: Scenario,
    port: int = typer.Option(5555, help="UDP port to listen on (0: any free one; the line printed names it)"),
    host: str = typer.Option("127.0.0.1", help="address to listen on"),
    out: Path = typer.Option(Path("out/twin"), help="writes twin.npz (ground truth) and twin.json here"),
    fault: list[str] = typer.Option([], "--fault", help="faults to inject (as for run --bridge)"),
    seed: int = typer.Option(0, help="seeds the injected faults"),
    duration: float | None = typer.Option(None, help="s to serve (default: the scenario's duration)"),
    verbose: bool = False,
):
    """The scenario's MuJoCo twin as a robot on UDP (docs/protocol.md): 1 kHz at wall-clock pace,
    a measurement every cycle, the received torques applied, the drives' watchdog; for the
    scenario's duration after a controller said hello."""
    _setup_logging(verbose)
    from .experiments.bridged import faults_from, serve
    from .experiments.scenario import load_scenario

    faults = faults_from(fault, seed)
    sc = load_scenario(scenario)
    _check_duration(duration)
    summary = serve(sc, port, out, faults, host=host, announce=lambda line: print(line, flush=True), duration=duration)
    console.print(f"twin ended ({summary['ended']}); wrote {out}/twin.npz, twin.json")


@_command("control")
def control_cmd(
    scenario: Scenario,
    robot: str = typer.Option(..., "--robot", help="the robot: udp://HOST:PORT (parasafe serve-twin)"),
    cpu: int = typer.Option(-1, help="pin the real-time loop to this CPU (-1: any)"),
    out: Path = typer.Option(Path("out/control"), help="writes the flight recorder and control.json here"),
    timeout: float = typer.Option(5.0, help="s to wait for the robot's answer to the handshake"),
    die_at: float | None = typer.Option(None, hidden=True, help="fault injection: SIGKILL at this robot time (s)"),
    stand_in: bool = typer.Option(
        False, "--stand-in", help="run the joint-PD stand-in cycle (C++) instead of the scenario's controller"
    ),
    verbose: bool = False,
):
    """The controller process: the real-time loop (SCHED_FIFO where permitted) drives the cycle
    (the scenario's controller, or --stand-in) through the UDP robot interface until the robot
    ends the session."""
    _setup_logging(verbose)
    from .bridge.control import check_cpu
    from .bridge.settings import LoopSettings
    from .experiments.bridged import control
    from .experiments.scenario import load_scenario

    check_cpu(cpu)
    sc = load_scenario(scenario)
    result = control(sc, robot, out, LoopSettings(cpu=cpu, connect_timeout=timeout), die_at=die_at, stand_in=stand_in)
    s = result["stats"]
    console.print(
        f"controller ended ({result['ended']}): {s['cycles']} cycles, {s['missed_deadlines']} missed deadlines, "
        f"jitter p99 {s['jitter_us']['p99']:.1f} us; wrote {out}/control.json, records.bin, events.jsonl"
    )


@_command()
def check(scenarios: Scenarios):
    """Validate scenarios without running them: the planned motion, its first contact and the bodies
    touched, and every warning. Every file is checked; each that cannot run gets one error line
    (file, key, value), and the exit status is then 2."""
    from .experiments.scenario import scenario_files

    paths = scenario_files(scenarios)
    bad = 0
    for path in paths:
        try:
            _check_one(path)
        except EXPECTED_ERRORS as exc:
            bad += 1
            _print_error(exc)
    if bad:
        if len(paths) > 1:
            err_console.print(f"{bad} of {len(paths)} scenarios cannot run", highlight=False)
        raise typer.Exit(code=2)


def _check_one(path: Path) -> None:
    from .experiments.build import build
    from .experiments.checks import planned_peak_speed
    from .experiments.scenario import load_scenario

    sc = load_scenario(path)
    setup = build(sc, warn=False)
    start, goal = sc.file_value("motion.start"), sc.file_value("motion.goal")
    console.print(f"[bold]{escape(sc.name)}[/] ({escape(sc.source)}): ok", highlight=False)
    console.print(
        f"  motion: {list(start)} -> {list(goal)} (x m, y m, phi deg), {sc.motion.speed:g} m/s requested, "
        f"planned peak {planned_peak_speed(setup.task):.3f} m/s, task {setup.task.duration:.3f} s; "
        f"run {sc.duration:g} s",
        highlight=False,
    )
    p, ob = setup.planned, setup.obstacle
    if ob is None or p is None:  # build plans the first contact of every obstacle: both or neither
        console.print("  no obstacle (free motion)", highlight=False)
    else:
        when = "never touched" if p.time_s is None else f"first contact at {p.time_s:.3f} s: {', '.join(p.bodies)}"
        console.print(
            f"  obstacle: {ob.kind} at [{ob.position[0]:.4f}, {ob.position[1]:.4f}] m, radius {ob.radius:g} m, "
            f"region {ob.region}; planned {when}",
            highlight=False,
        )
    for w in setup.warnings:
        console.print(f"  [yellow]warning:[/] {escape(w)}", highlight=False)


@_command()
def scenarios(
    keys: bool = typer.Option(False, "--keys", help="list every scenario key with its default and unit"),
    markdown: bool = typer.Option(False, "--markdown", help="with --keys: the markdown table of docs/scenario.md"),
    show: str | None = typer.Option(None, "--show", metavar="NAME", help="print a shipped scenario file to copy"),
):
    """List the shipped scenarios, print one (--show NAME), or list the scenario file's keys (--keys)."""
    from .experiments.scenario import keys_markdown, library, load_scenario, scenario_path, schema_rows

    if show is not None:
        typer.echo(scenario_path(show).read_text(), nl=False)
        return
    if keys:
        if markdown:
            typer.echo(keys_markdown(), nl=False)
            return
        rows = ([escape(v) for v in row] for row in schema_rows())
        console.print(_table("scenario keys (docs/scenario.md)", ("key", "default", "unit", "meaning"), rows))
        return
    title = "shipped scenarios (parasafe run NAME; parasafe scenarios --show NAME)"
    console.print(_table(title, ("name", "description"), ((n, load_scenario(n).description) for n in library())))


@_command()
def bench(
    json_out: Path | None = typer.Option(None, "--json", help="also write the figures as JSON"),
    reproduce: bool = typer.Option(True, help="also time `parasafe reproduce --quick` (see its --help)"),
    strict: bool = typer.Option(False, "--strict", help="exit status 1 when a figure misses its target"),
    cycles: int | None = typer.Option(
        None, "--cycles", min=100, help="controller cycles to time (default: one replay of the recorded run)"
    ),
):
    """Timing of the 1 kHz pieces on one core (model update, controller cycle, classifier, twin) and the
    wall time of `reproduce --quick`, each beside this machine's yardstick (a NumPy 3x3 solve timed
    in the same run) and its design target (met or missed). The timed pieces take under a minute;
    `reproduce --quick` adds 2-10 min on 2 cores (README, "Benchmarks")."""
    from .studies.bench import load_average, machine, run_bench, target_met

    before = machine()
    # plain progress lines, no live spinner: its refresh thread would take the GIL from the timed loops
    res = run_bench(lambda name: console.print(f"benchmarking {name} ..."), with_reproduce=reproduce, cycles=cycles)
    load_after = load_average()
    yardstick = res["reference_numpy_solve3_us"]["median"]
    missed = [name for name, v in res.items() if target_met(name, v, yardstick) is False]
    console.print(_bench_table(res, yardstick))
    console.print(
        f"yardstick: numpy.linalg.solve of a 3x3 system, median {yardstick:.1f} us on this machine now; "
        f"targets missed: {', '.join(missed) if missed else 'none'}",
        highlight=False,
    )
    load = f"{before['load_average_1min']:g} -> {load_after:g}"
    console.print(
        f"machine: {before['cpu']}, {before['logical_cpus']} logical CPUs, load average (1 min) {load}; "
        f"{before['date_utc']}; core built by {before['core_compiler']}",
        highlight=False,
    )
    res["targets_missed"] = missed
    res["machine"] = {**before, "load_average_1min_after": load_after}
    if json_out:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps(res, indent=2) + "\n")
        console.print(f"wrote {json_out}")
    if strict and missed:
        raise typer.Exit(code=1)


def _parts(name: str, v: object) -> list[tuple[str, object]]:
    """A bench figure as table rows: itself, or each of its parts (a figure of figures)."""
    if isinstance(v, dict) and "median" not in v:
        return [(f"{name} {part}", figure) for part, figure in v.items()]
    return [(name, v)]


def _bench_table(res: dict, yardstick: float) -> Table:
    """A row per figure (per part of a figure of figures), its percentiles and its target, met or missed."""
    from .studies.bench import target_met, target_text

    rows = []
    for name, v in res.items():
        met = target_met(name, v, yardstick)
        mark = {None: "", True: "yes", False: "[bold red]MISSED[/]"}[met]
        target = target_text(name) if met is not None else ""
        for label, figure in _parts(name, v):
            if isinstance(figure, dict):
                cells = [f"{figure[s]:.1f}" for s in PERCENTILES] + [f"{figure['median'] / yardstick:.1f}"]
            else:
                cells = ["-" if figure is None else f"{figure}", "", "", "", ""]
            rows.append([label, *cells, target, mark])
    columns = ("quantity", *PERCENTILES, "in yardsticks", "target", "met")
    return _table("parasafe bench (one core of this machine)", columns, rows)


@_command()
def reproduce(
    out: Path = typer.Option(Path("out/reproduce"), help="output directory"),
    quick: bool = typer.Option(
        False, "--quick", help='fewer seeds and grid points (2-10 min on 2 cores, README "Benchmarks")'
    ),
    workers: Workers = None,
):
    """The paper's experiments on the twin: Figs. 5, 7, 8a, 8b, 10, 11, tables and report.md."""
    from .studies.reproduce import reproduce as run_reproduce

    s = run_reproduce(out, quick, workers)
    # markup=False: the report's markdown ("![...](fig.png)", "[N, N, Nm]") is text, not Rich markup
    console.print((out / "report.md").read_text(), markup=False, highlight=False)
    console.print(
        f"{s['runs'] + s['clamping_runs']} runs ({s['runs']} figure runs, {s['clamping_runs']} clamping runs) and the "
        f"estimator study in {s['wall_time_s']:.0f} s; figures, CSV tables and report.md in {out}/",
        markup=False,
        highlight=False,
    )


@_command()
def render(
    scenario: Scenario,
    out: Path = typer.Option(..., "--out", help="video file: .mp4 (H.264) or .gif"),
    fps: float = typer.Option(50.0, help="frames per second of the video"),
    slowmo: float = typer.Option(0.25, help="slow-motion factor: simulated seconds per second of video"),
    width: int = typer.Option(640, help="pixels"),
    height: int = typer.Option(480, help="pixels"),
    start: float | None = typer.Option(None, help="s, window start (default: 0.3 s before the planned contact)"),
    end: float | None = typer.Option(
        None, help="s, window end (default: max(0.7 s, 0.1 m / task speed) after the planned contact)"
    ),
    model: Model = None,
    strategy: Strategy = None,
    verbose: bool = False,
):
    """Offscreen video of a run (top view, obstacle, contact force arrow, controller mode); headless."""
    _setup_logging(verbose)
    from .viz.render import prepare_gl_env

    prepare_gl_env()  # before anything imports mujoco: a headless OpenGL backend
    from .viz.render import render_scenario

    sc = _load_one(scenario, strategy)
    with console.status(f"rendering {sc.name}") as status:

        def progress(done, total):
            if done % 10 == 0 or done == total:
                status.update(f"rendering {sc.name}: frame {done}/{total}")

        res = render_scenario(
            sc,
            out,
            fps=fps,
            speed=slowmo,
            width=width,
            height=height,
            t_start=start,
            t_end=end,
            model_dir=model,
            progress=progress,
        )
    console.print(
        f"wrote {res.path}: {res.frames} frames {width}x{height}, t = {res.t_start:.3f} to {res.t_end:.3f} s "
        f"at x{slowmo:g} speed ({res.frames_per_s:.1f} frames/s rendered, {res.wall_s:.1f} s in all)",
        highlight=False,
    )


@_command()
def view(
    scenario: Scenario,
    model: Model = None,
    strategy: Strategy = None,
    realtime: float = typer.Option(1.0, help="speed of the live run relative to the wall clock"),
    verbose: bool = False,
):
    """Interactive MuJoCo viewer with the controller running live: push the robot with the mouse
    (double-click a body, then Ctrl + right-drag) and watch detection and reaction."""
    _setup_logging(verbose)
    from .viz.viewer import display_problem

    problem = display_problem()
    if problem:
        raise ParasafeError(problem)
    from .viz.viewer import view as run_viewer

    sc = _load_one(scenario, strategy)
    with contextlib.suppress(KeyboardInterrupt):  # Ctrl+C in the terminal ends the viewer, as closing it does
        run_viewer(sc, model_dir=model, realtime=realtime, report=lambda msg: console.print(msg, highlight=False))


ROBUSTNESS_COLUMNS = (
    "fault",
    "false det. (free)",
    "missed",
    "max force N",
    "max release ms collision / clamping",
    "unreleased",
    "max |F^|/eps_r before contact",
    "max |tau|/limit",
    "trips",
)


def robustness_table(summary: list, title: str) -> Table:
    cells = (
        (
            s.fault + (" (stress)" if s.level == "stress" else ""),
            f"{s.false_detections_free}/{s.free_runs}",
            f"{s.missed_contacts}/{s.contact_runs}",
            _fmt(s.max_contact_force_N),
            f"{_fmt(s.max_collision_release_ms, 0)} / {_fmt(s.max_clamping_release_ms, 0)}",
            str(s.unreleased),
            _fmt(s.max_free_F_hat_ratio, 2),
            _fmt(s.max_torque_ratio, 2),
            s.trip_codes or "0",
        )
        for s in summary
    )
    return _table(title, ROBUSTNESS_COLUMNS, cells, right=ROBUSTNESS_COLUMNS[1:-1])


@_command()
def robustness(
    out: Path = typer.Option(Path("out/robustness"), help="output directory"),
    quick: bool = typer.Option(False, "--quick", help="3 contact scenarios and 1 free motion per fault"),
    workers: Workers = None,
    fault: list[str] | None = typer.Option(None, "--fault", help="run only this fault (repeatable; default: all)"),
    sets: Sets = [],  # noqa: B006 (Typer reads the default, never mutates it)
):
    """Contact scenarios and free motions under seeded faults (sensor noise, torque constant, mass and
    friction error, delay, lost frames): table, robustness.csv/.json, robustness.png and report.md."""
    from .studies.robustness import robustness as run_robustness

    res = run_robustness(out, quick=quick, workers=workers, faults=fault or None, settings=_key_values(sets))
    console.print(robustness_table(res.summary, f"robustness sweep ({len(res.runs)} runs, {res.wall_time_s:.0f} s)"))
    for f, found in res.findings.items():
        if found["breaks"]:
            console.print(f"[bold]{f}[/]: " + "; ".join(found["breaks"]), highlight=False)
    console.print(f"wrote {out}/robustness.csv, robustness_runs.csv, robustness.json, robustness.png, report.md")


@_command()
def soak(
    minutes: float = typer.Option(10.0, help="simulated minutes (10 = 600k cycles at 1 kHz)"),
    seed: int = typer.Option(0, help="seeds the motions, contacts, sensor noise and model error"),
    out: Path | None = typer.Option(None, help="write soak.json (summary and every episode) here"),
    estimator: str | None = typer.Option(
        None, help="momentum | kalman | fusion (default: the scenario default); docs/estimators.md"
    ),
    bridge: bool = typer.Option(
        False,
        "--bridge",
        help="each episode across the bridge (twin server and controller, wall clock; --minutes: the sessions) "
        "and in lock-step; also writes bridge.json",
    ),
    fault: list[str] = typer.Option([], "--fault", help="with --bridge: faults to inject (as for run --bridge)"),
    sets: Sets = [],  # noqa: B006 (Typer reads the default, never mutates it)
):
    """Endurance: random task motions with random contacts on one continuously running twin. Exit
    status 1 if the supervisor tripped, F^ reached the detector's threshold (in motion) or its floor
    (at rest), grew from the first half of the run to the second (drift), or a contact was missed or
    not released (README, "Two bounds on the estimate in free motion"). With --bridge: each episode
    a scenario run across the bridge and in lock-step (studies.bridge_soak); exit status 1 if a
    bridged episode tripped, detected falsely, missed or did not release a contact, or differs from
    its lock-step run by more than 2 ms (detection, release) or 10 % (largest force)."""
    if bridge:
        if sets:
            raise InputError("--set: not with --bridge (its episodes are shipped scenarios)")
        _soak_bridged(minutes, seed, out, estimator, fault)
        return
    if fault:
        raise InputError("--fault: only with --bridge")
    _soak_twin(minutes, seed, out, estimator, sets)


def _soak_twin(minutes: float, seed: int, out: Path | None, estimator: str | None, sets: list[str]) -> None:
    from .studies.soak import DRIFT_ALLOWANCE, DRIFT_GROWTH
    from .studies.soak import soak as run_soak

    s, _ = run_soak(minutes, seed, out, estimator=estimator, settings=_key_values(sets))
    rows = [
        ("cycles", f"{s.cycles}"),
        ("wall time", f"{s.wall_s:.1f} s"),
        ("cycles per second", f"{s.cycles_per_s:.0f} (x{s.realtime_factor:.2f} real time)"),
        ("episodes (contact-free)", f"{s.episodes} ({s.contact_free_episodes})"),
        _contacts_row(s),
        (
            "gentle contacts (below eps_r by design): count, max force",
            f"{s.gentle_contacts}, " + _fmt(s.gentle_contacts_max_force_N) + " N",
        ),
        ("false detections", f"{s.false_detections}"),
        ("zero-g episodes", f"{s.zero_g_episodes}"),
        ("probes at rest: turns / found the drives' friction", f"{s.rest_probes} / {s.rest_probes_free}"),
        ("max contact force", _fmt(s.max_contact_force_N) + " N"),
        ("max reaction to release", _fmt(s.max_reaction_to_release_ms, 0) + " ms"),
        _trips_row(s),
        ("max |F^| contact-free (N, N, Nm)", _each(s.max_free_F_hat, 2)),
        ("max |F^| / detector's threshold, contact-free", f"{s.max_free_threshold_ratio:.3f} (limit 1)"),
        ("max |F^| at rest / threshold floor", f"{s.max_rest_F_hat_ratio:.3f} (limit 1)"),
        (
            "drift: at rest, first half / second half of the run",
            f"{s.rest_F_hat_ratio_first_half:.3f} / {s.rest_F_hat_ratio_second_half:.3f} "
            f"(limit: second <= {DRIFT_GROWTH:g} x first + {DRIFT_ALLOWANCE:g})",
        ),
        (
            "RSS start / after warm-up / end",
            f"{s.rss_start_MB:.1f} / {s.rss_after_warmup_MB:.1f} / {s.rss_end_MB:.1f} MB",
        ),
        (
            "cycles over 1 ms: CPU time (the cycle's own) / wall clock (preemption included)",
            f"{s.cpu_overruns} / {s.overruns}",
        ),
        (
            "the compiled cycle's largest step: wall clock / CPU time",
            f"{s.largest_cycle_us:.1f} / {s.largest_cycle_cpu_us:.1f} us",
        ),
    ]
    console.print(quantities(f"parasafe soak: {s.minutes:g} simulated minutes, seed {s.seed}", rows))
    _verdict("soak", s.ok, f"; wrote {out}/soak.json" if out else "")


def _contacts_row(s) -> tuple[str, str]:
    return (
        "contacts placed / touched / detectable / detected / released",
        f"{s.contacts_placed} / {s.contacts_touched} / {s.contacts_detectable} / "
        f"{s.contacts_detected} / {s.contacts_released}",
    )


def _trips_row(s) -> tuple[str, str]:
    return (
        "supervisor trips",
        f"{s.supervisor_trips}" + "".join(f"; {x['reason']} (episode {x['episode']})" for x in s.trips),
    )


def _verdict(what: str, ok: bool, notes: str) -> None:
    """The soak's last line: passed or FAILED, then the notes; exit status 1 when it failed."""
    console.print(f"{what} " + ("[bold green]passed[/]" if ok else "[bold red]FAILED[/]") + notes)
    if not ok:
        raise typer.Exit(code=1)


def _soak_bridged(minutes: float, seed: int, out: Path | None, estimator: str | None, fault: list[str]) -> None:
    from .experiments.bridged import faults_from
    from .studies.bridge_soak import bridge_soak

    s, b, _ = bridge_soak(minutes, seed, out, faults=faults_from(fault, seed), estimator=estimator)
    d, ls = s.differences, s.lockstep
    rows = [
        ("episodes (contact-free)", f"{s.episodes} ({s.contact_free_episodes})"),
        ("sessions / wall time", f"{s.session_s:.1f} s / {s.wall_s:.1f} s"),
        _contacts_row(s),
        (
            "lock-step: detectable / detected / released",
            f"{ls.contacts_detectable} / {ls.contacts_detected} / {ls.contacts_released}",
        ),
        ("false detections (lock-step)", f"{s.false_detections} ({ls.false_detections})"),
        ("max contact force", _fmt(s.max_contact_force_N) + " N"),
        (
            "vs lock-step: largest detection / release difference",
            f"{_fmt(d.max_detection_ms)} / {_fmt(d.max_release_ms)} ms (target 2 ms)",
        ),
        ("vs lock-step: largest force difference", _fmt(d.max_force_relative, 3) + " (target 0.1)"),
        ("episodes beyond the targets", ", ".join(map(str, d.mismatched_episodes)) or "none"),
        _trips_row(s),
        *_deadline_rows(b),
        _packets_row(b),
        (
            "watchdog events",
            ", ".join(f"{e['event']} (episode {e['episode']}, {e['t']:.3f} s)" for e in b["watchdog_events"]) or "none",
        ),
    ]
    title = f"parasafe soak --bridge: {s.minutes:g} minutes of wall-clock sessions, seed {s.seed}"
    console.print(quantities(title, rows))
    deadlines = "met" if s.deadlines_ok else "(0.1 %, < 3 in a row, p99 <= 100 us) missed"
    written = f"; wrote {out}/soak.json, bridge.json" if out else ""
    _verdict("soak --bridge", s.ok and s.matches_lockstep, f"; deadline targets {deadlines}{written}")


@_command()
def dataset(
    out: Path = typer.Option(..., "--out", help="data set file (.npz)"),
    size: str = typer.Option("full", help="small (seconds, for tests) | full (>= 80k samples, minutes)"),
    seed: int = typer.Option(0, help="seeds every run's draws, sensor noise and model error"),
    workers: Workers8 = None,
    backend: str = typer.Option("joblib", help="joblib | ray (the ray extra; RAY_ADDRESS for a cluster)"),
):
    """Generate the classifiers' data set on the twin (observer in the loop): collisions on all seven
    bodies and clampings of each chain at several robot configurations."""
    from .learn.dataset import generate, summary

    ds = generate(size, seed=seed, workers=workers, backend=backend)
    ds.metadata["file"] = str(out)
    path = ds.save(out)
    s = summary(ds)
    counts = [*s["per_configuration"].items(), ("all", s)]
    rows = ((name, str(v["collision"]), str(v["clamping"])) for name, v in counts)
    columns = ("configuration", "collision samples", "clamping samples")
    console.print(_table(f"data set {path} (size {size}, seed {seed})", columns, rows, right=columns[1:]))
    console.print(
        f"{s['samples']} samples (chains 1/2/3: {s['chain']['1']}/{s['chain']['2']}/{s['chain']['3']}) from "
        f"{s['runs_with_samples']} of {s['runs']} runs ({s['runs_discarded']} discarded: wrong body hit "
        f"first) in {ds.metadata['generation_wall_s']:.0f} s",
        highlight=False,
    )


@_command()
def train(
    dataset_file: Path | None = typer.Argument(None, metavar="FILE", help="data set from `parasafe dataset`"),
    out: Path | None = typer.Option(None, "--out", help="model directory to write"),
    export_only: Path | None = typer.Option(
        None,
        "--export-only",
        metavar="DIR",
        help="train nothing: write DIR/weights.bin (the core's weights file) from DIR's weights.npz and model.json",
    ),
    features: str = typer.Option(
        "closing",
        help="paper (F_ext, d) | extended (+ the link-2 angle) | chain_frames (+ every chain's frame) | "
        "nearest_chain (+ the link-2 angle and the nearest chain's frame) | closing (nearest_chain + how fast "
        "its elbow closes: the default)",
    ),
    holdout: int | None = typer.Option(None, help="configuration held out for the test (default: the last)"),
    seed: int = typer.Option(0, help="seeds the subsampling and the networks' initial weights"),
    grid: str = typer.Option("full", help="full (minutes) | quick (two points, seconds: smoke tests)"),
    outer_cv: bool = typer.Option(
        False,
        "--outer-cv",
        help="also hold out every configuration in turn (one training each), recorded in model.json",
    ),
    workers: int | None = typer.Option(None, min=1, help="parallel grid-search fits (default: all cores)"),
):
    """Grid search, training and held-out test of the two FNNs (collision vs clamping, clamped chain)."""
    if export_only is not None:
        from .contact.fnn import write_core_weights

        if dataset_file is not None or out is not None:
            raise InputError("--export-only DIR takes no data set and no --out: it rewrites DIR/weights.bin")
        console.print(f"wrote {write_core_weights(export_only)}", highlight=False)
        return
    if dataset_file is None or out is None:
        raise InputError("parasafe train needs a data set FILE and --out DIR (or --export-only DIR)")
    from .learn.dataset import load_dataset
    from .learn.evaluate import evaluate
    from .learn.train import grid_settings
    from .learn.train import train as train_model

    ds = load_dataset(dataset_file)
    # model.json records the command: as typed at the parasafe script, else (python -m, tests) the options that
    # change the model (--workers only changes how fast)
    command = (
        " ".join(["parasafe"] + sys.argv[1:])
        if sys.argv and sys.argv[0].endswith("parasafe")
        else f"parasafe train {dataset_file} --out {out} --features {features} --seed {seed} --grid {grid}"
        + (f" --holdout {holdout}" if holdout is not None else "")
        + (" --outer-cv" if outer_cv else "")
    )
    settings = grid_settings(grid, features=features, holdout=holdout, seed=seed, workers=workers)
    path, nets = train_model(ds, out, settings, command=command, outer_cv=outer_cv)
    res = evaluate(path)
    _print_evaluation(res)
    _print_training(nets, res.get("outer_cv"))
    console.print(f"wrote {path}/weights.npz, weights.bin, model.json, confusion.png, evaluation.json")


def _print_training(nets: dict, cv: dict | None) -> None:
    """Each network's grid-search choice, and the held-out configurations of --outer-cv."""
    for name, n in nets.items():
        console.print(
            f"{name} network: {n.best['layers']} x {n.best['neurons']} tanh, alpha {n.best['alpha']:g} "
            f"(grid-search score {n.best['score']:.3f})",
            highlight=False,
        )
    for h, fold in (cv["folds"] if cv else {}).items():
        console.print(
            f"held out configuration {h}: balanced accuracy collision/clamping "
            f"{_percent(fold['clamping']['balanced_accuracy'])}, chain {_percent(fold['chain']['balanced_accuracy'])}",
            highlight=False,
        )


@_command()
def evaluate(
    model_dir: Path = typer.Argument(..., metavar="DIR", help="model directory from `parasafe train`"),
    dataset_file: Path | None = typer.Option(
        None, "--dataset", help="recompute on this data set's held-out configuration"
    ),
    out: Path | None = typer.Option(None, help="output directory (default: the model directory)"),
):
    """Row-normalised confusion matrices (paper Fig. 7) of both networks on the held-out configuration."""
    from .learn.evaluate import evaluate as evaluate_model

    ds = None
    if dataset_file is not None:
        from .learn.dataset import load_dataset

        ds = load_dataset(dataset_file)
    res = evaluate_model(model_dir, ds, out)
    _print_evaluation(res)
    if "by_time_since_detection" in res:
        windows = ", ".join(
            f"{w['from_ms']:g}-{w['to_ms']:g} ms: {_percent(w['balanced_accuracy'])}"
            for w in res["by_time_since_detection"]
        )
        c = res["clampings_at_detection"]
        console.print(f"collision/clamping, balanced, by time since the detection: {windows}", highlight=False)
        n = c["one_link"] + c["both_links"]
        console.print(
            f"clampings with one link on the object at the detection: {c['one_link']} of {n}", highlight=False
        )
    console.print(f"wrote {res['png']} and evaluation.json")


@_command("closed-loop")
def closed_loop_cmd(
    model_dir: str = typer.Argument("default", metavar="[DIR]", help="model directory (default: the shipped networks)"),
    out: Path = typer.Option(Path("out/closed_loop"), "--out", help="writes closed_loop.csv and closed_loop.json"),
    size: str = typer.Option("full", help="small (30 runs) | full (78 runs; the time it takes: README)"),
    workers: Workers8 = None,
):
    """The classifiers in the closed loop (strategy auto) on scenarios no data set holds: unseen start
    poses, fresh draws, an unseen body region. Confusion of the answers and of Algorithm 1's decisions."""
    from .config import json_default
    from .experiments.batch import write_csv
    from .learn.closed_loop import closed_loop_study

    if model_dir != "default" and not (Path(model_dir) / "model.json").is_file():
        raise InputError(f"{model_dir} is not a model directory (no model.json): train one with `parasafe train`")
    runs, summ = closed_loop_study(model_dir, size, workers)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "closed_loop.csv", [asdict(r) for r in runs])
    (out / "closed_loop.json").write_text(json.dumps(summ, indent=1, default=json_default) + "\n")
    answers = ("collision", "clamping", "none")
    for what in ("classified", "decided"):
        c = summ[what]
        rows = ((kind, *[str(v) for v in row.values()]) for kind, row in c["confusion"].items())
        console.print(_table(f"{what} at detection (runs)", ("true \\ " + what, *answers), rows, right=answers))
        console.print(
            f"{what}: accuracy {_percent(c['accuracy'])}, balanced {_percent(c['balanced_accuracy'])}, "
            f"collision -> clamping {_percent(c['collision_to_clamping'])}, chain {_percent(c['chain_accuracy'])} "
            f"({c['chain_runs']} clampings)",
            highlight=False,
        )
    console.print(
        f"{summ['runs']} runs ({summ['discarded']} discarded, {summ['not_detected']} not detected), "
        f"{summ['released']} released, {summ['zero_g']} zero-g, {summ['faults']} faults; wrote {out}",
        highlight=False,
    )


def _print_evaluation(res: dict) -> None:
    from .learn.evaluate import LABELS, TITLES

    for name, rep in res["networks"].items():
        labels = [LABELS[name].get(c, str(c)) for c in rep["classes"]]
        rows = ((lab, *[_percent(v) for v in row]) for lab, row in zip(labels, rep["confusion_normalized"]))
        caption = f"held-out configuration {res['holdout_configuration']} ({res.get('holdout_name')}), n = {rep['n']}"
        columns = ("true \\ predicted", *labels)
        console.print(_table(f"{TITLES[name]} (row-normalised)", columns, rows, right=labels, caption=caption))
        console.print(
            f"accuracy {_percent(rep['accuracy'])}, balanced {_percent(rep['balanced_accuracy'])}", highlight=False
        )


@_command("calibrate")
def calibrate_cmd(
    logs: list[Path] = typer.Argument(..., help="free-motion logs: log.npz files or `parasafe run` output directories"),
    out: Path = typer.Option(..., "--out", help="calibration file to write (TOML)"),
    estimator: str = typer.Option("momentum", help="the estimator that ran in the logs: its thresholds are fitted"),
    robot: str = typer.Option(
        "planar_3rrr_testbench", help="the robot file the logs ran with (the controller's model)"
    ),
    margin: float | None = typer.Option(
        None,
        help="thresholds sit this much above the worst free-motion estimate "
        "(default: the calibration's, experiments.calibrate.MARGIN_DEFAULT)",
    ),
    corrections: bool = typer.Option(True, help="identify friction and inertia corrections (else thresholds only)"),
):
    """Fit detection thresholds (floor + acceleration and velocity gains), and the friction and inertia
    corrections the logs determine, from logs of motions without contact (docs/estimators.md)."""
    from .control.estimators import EstimatorSettings
    from .experiments.calibrate import calibrate
    from .model.params import read_params
    from .model.robot import Robot

    model = Robot(read_params(None if robot == "planar_3rrr_testbench" else robot))
    given = {} if margin is None else {"margin": margin}
    cal = calibrate(list(logs), model, EstimatorSettings(kind=estimator), corrections=corrections, **given)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(cal.to_toml())
    th = cal.thresholds
    rows = [
        ("inertia scale", f"{cal.inertia_scale:.3f}"),
        *[(f"{key} scale", _each(factors, 3)) for key, factors in cal.friction_scale.items()],
        ("floor (N, N, Nm)", _each(th.floor, 2)),
        ("accel_gain (N per m/s^2, Nm per rad/s^2)", _each(th.accel_gain, 3)),
        ("velocity_gain (N per m/s, Nm per rad/s)", _each(th.velocity_gain, 3)),
        ("largest |F^| in the logs (N, N, Nm)", _each(cal.free_F_hat_max, 2)),
    ]
    title = f"parasafe calibrate: {len(logs)} logs, {cal.samples} samples, estimator {estimator}"
    console.print(quantities(title, rows))
    console.print(f"wrote {out}")


@_command("estimators")
def estimators_cmd(
    out: Path = typer.Option(Path("out/estimators"), help="output directory (estimators.csv, runs.csv, estimators.md)"),
    quick: bool = typer.Option(False, "--quick", help="fewer calibration and free motions (~minutes)"),
    workers: int | None = typer.Option(1, min=1, help="parallel workers"),
):
    """Each estimator with a fixed and with the adaptive threshold on the same runs: detection delay,
    max force, release time, noise floor of F^ in free motion, false alarms per simulated minute."""
    from .studies.estimators import StudySettings, markdown_table, run_study

    s = StudySettings(workers=workers) if not quick else StudySettings(8, 0.5, workers=workers)
    res = run_study(s, out=out)
    console.print(markdown_table(res.summary))
    console.print(f"wrote {out}/estimators.csv, runs.csv, thresholds.json, estimators.md")


study_app = typer.Typer(no_args_is_help=True, help="Studies that look for failures on their own.")
app.add_typer(study_app, name="study")


@_command("clamping", study_app)
def study_clamping(
    poses: int = typer.Option(60, min=0, help="random clampings (pose, chain, speed 0.05-0.4 m/s, mount)"),
    squeezes: int = typer.Option(12, min=0, help="slow squeezes that settle low at the task's end"),
    free: int = typer.Option(6, min=0, help="random free motions (0.4-1.5 m/s), besides the shipped ones"),
    noise: list[float] = typer.Option([1.0, 2.0, 3.0], help="sensor noise scales of the free motions (repeat)"),
    library_runs: bool = typer.Option(True, "--library/--no-library", help="also every shipped scenario"),
    seed: int = typer.Option(0, min=0, help="seeds the draws"),
    out: Path = typer.Option(
        Path("out/study_clamping"), help="writes rows.csv, summary.md, summary.json, failures.png"
    ),
    workers: Workers = None,
    sets: Sets = [],  # noqa: B006 (Typer reads the default, never mutates it)
):
    """Random clampings, the shipped scenarios, slow squeezes and free motions at 1x-3x noise, each run
    classed by its failures (pressed harder, above 140 N, supervisor trip, not released, trapped at low
    squeeze, wrong decision, elbow-opening step halved or too large, false detection), counted in a table."""
    from .studies.failures import Sizes, clamping_failure_study

    sizes = Sizes(poses, squeezes, free, library_runs, tuple(noise), seed, _key_values(sets))
    clamping_failure_study(out, sizes, workers)
    typer.echo((out / "summary.md").read_text())
    console.print(f"wrote {out}/rows.csv, summary.md, summary.json, failures.png", highlight=False)


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    main()  # typer exits with the command's status

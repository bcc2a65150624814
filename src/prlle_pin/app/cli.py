"""The ``prlle`` command line; bad input is one line naming the field, never a traceback."""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._io import replace_folder, write_file
from .._version import __version__
from ..errors import InertiaRepairWarning, MissingDependencyError, ParameterError, PrlleError
from ..model.anthropometry import PRESETS, SEXES, Subject
from ..model.parameters import LINK_NAMES, PUBLISHED_SETS, ModelParameters, parameter_set
from ..model.urdf import KINDS, build_urdf
from ..naming import ACTUATED_JOINTS, SIDES
from ..sim.active import ACTUATORS
from ..sim.plant import BRACES, PLANTS
from ..sim.result import RUN_FILES, to_json
from .meshcat_server import DEFAULT_HOST, DEFAULT_PORT


def owned_by_simulate(entry: Path) -> bool:
    """Whether an entry of an output folder (written before manifests) is a run's output."""
    name = entry.name
    return (
        name in RUN_FILES
        or name == "metrics.json"
        or (name.startswith("assist_") and entry.is_dir())
        or (name.startswith("fig") and name.endswith(".png"))
    )


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_source(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("model (one of)")
    group.add_argument("--params", choices=PUBLISHED_SETS, help="a published parameter set")
    group.add_argument("--subject", choices=tuple(PRESETS), help="one of the paper's children")
    group.add_argument("--age", type=float, help="custom child: age [years]")
    group.add_argument("--sex", choices=SEXES, help="custom child: sex")
    group.add_argument("--height", type=float, help="custom child: height [m]")
    group.add_argument("--mass", type=float, help="custom child: body mass [kg]")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="refuse, do not repair, non-physical published inertias",
    )


def _source(args: argparse.Namespace, default: str | None = "plle-sim") -> ModelParameters:
    custom = {k: getattr(args, k) for k in ("age", "sex", "height", "mass")}
    given = [k for k, v in custom.items() if v is not None]
    chosen = [k for k in ("params", "subject") if getattr(args, k)] + (["custom"] if given else [])
    if len(chosen) > 1:
        raise ParameterError(
            "model",
            " and ".join(chosen),
            "only one of --params, --subject, or --age/--sex/--height/--mass",
        )
    if given:
        missing = [k for k in custom if custom[k] is None]
        if missing:
            raise ParameterError(
                "--" + missing[0], None, "all of --age, --sex, --height, --mass for a custom child"
            )
        source: str | Subject = Subject(**custom, name="custom")
    else:
        source = args.params or args.subject or default
        if source is None:
            raise ParameterError(
                "model", None, "--params, --subject or --age/--sex/--height/--mass"
            )
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", InertiaRepairWarning
        )  # the repairs are reported from params.notes
        return parameter_set(source, strict=args.strict)


def _cmd_urdf(args: argparse.Namespace) -> int:
    if args.all:
        from ..model.exports.render_all import default_folder, render_all

        out = Path(args.out) if args.out else default_folder()
        if out is None:
            raise ParameterError("--out", None, "a folder (there is no checkout's urdf/ here)")
        paths = render_all(check_out(out))
        print(f"wrote {len(paths)} URDFs to {out}", file=sys.stderr)
        return 0
    params = _source(args)
    text = build_urdf(params, args.kind)
    if args.out:
        path = write_file(args.out, text)
        print(f"wrote {args.kind} URDF of {params.name} to {path}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from ..model.exports import export

    params = _source(args)
    path = export(params, args.format, args.out, args.kind)
    print(f"wrote {args.kind} {args.format} model of {params.name} to {path}", file=sys.stderr)
    return 0


def _info_dict(params: ModelParameters) -> dict:
    out: dict = {"name": params.name, "gravity_m_s2": params.gravity, "notes": list(params.notes)}
    if params.subject is not None:
        s = params.subject
        out["subject"] = {
            "age_years": s.age,
            "sex": s.sex,
            "height_m": s.height,
            "mass_kg": s.mass,
            "leg_length_m": s.leg_length,
            "upper_leg_length_m": s.upper_leg_length,
            "lower_leg_length_m": s.lower_leg_length,
            "foot_length_m": s.foot_length,
        }
    if params.device is not None:
        out["device"] = {
            "link_lengths_m": list(params.device.lengths),
            "link_masses_kg": list(params.device.masses),
            "total_mass_kg": params.device.total_mass,
        }
    out["links"] = []
    for side, leg in params.legs.items():
        for tree in ("exo", "child", "lumped"):
            for i, link in enumerate(getattr(leg, tree)):
                out["links"].append(
                    {
                        "side": side,
                        "tree": tree,
                        "link": i + 1,
                        "name": LINK_NAMES[i],
                        "length_m": leg.dh[i].a,
                        **link.as_dict(),
                    }
                )
    return out


def _cmd_info(args: argparse.Namespace) -> int:
    params = _source(args)
    info = _info_dict(params)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"parameter set: {info['name']}")
    if "subject" in info:
        s = info["subject"]
        print(
            f"subject: {s['sex']}, {s['age_years']:g} years, {s['height_m']:.3f} m, "
            f"{s['mass_kg']:.2f} kg; leg {s['leg_length_m']:.3f} m (upper "
            f"{s['upper_leg_length_m']:.3f}, lower {s['lower_leg_length_m']:.3f}), foot "
            f"{s['foot_length_m']:.3f} m"
        )
    if "device" in info:
        d = info["device"]
        lengths = ", ".join(f"{x * 1000:.1f}" for x in d["link_lengths_m"])
        print(f"device: link lengths [mm] {lengths}; total mass {d['total_mass_kg']:.2f} kg")
    header = (
        f"{'side':<6}{'tree':<7}{'link':<22}{'a [m]':>8}{'m [kg]':>9}{'cx':>9}{'cy':>9}{'cz':>9}"
        f"{'Ixx':>11}{'Iyy':>11}{'Izz':>11}{'Ixy':>11}{'Ixz':>11}{'Iyz':>11}"
    )
    print("CoM [m] and inertia about the CoM [kg·m²], in D–H frame i")
    print(header)
    for r in info["links"]:
        print(
            f"{r['side']:<6}{r['tree']:<7}{str(r['link']) + ' ' + r['name']:<22}"
            f"{r['length_m']:>8.4f}"
            f"{r['mass']:>9.4f}{r['com_x']:>9.4f}{r['com_y']:>9.4f}{r['com_z']:>9.4f}"
            + "".join(f"{r[k]:>11.3e}" for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
        )
    for note in info["notes"]:
        print(f"note: {note}")
    return 0


def _vector(text: str | None, name: str, n: int = 5) -> np.ndarray | None:
    if text is None:
        return None
    try:
        values = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise ParameterError(name, text, f"{n} comma-separated numbers") from None
    if values.shape != (n,) or not np.all(np.isfinite(values)):
        raise ParameterError(name, text, f"{n} comma-separated finite numbers")
    return values


def _cmd_query(args: argparse.Namespace) -> int:
    params = _source(args)
    q = _vector(args.q, "--q")
    v = _vector(args.v, "--v")
    a = _vector(args.a, "--a")
    v = np.zeros(5) if v is None else v
    if args.backend == "dh":
        from ..model.dh import DHChain

        leg = DHChain.for_leg(params, args.side)
    else:
        from ..model.lumped import LumpedLeg

        leg = LumpedLeg(params, args.side)
    result = {
        "params": params.name,
        "side": args.side,
        "backend": args.backend,
        "q": q.tolist(),
        "v": v.tolist(),
        "M": np.asarray(leg.mass_matrix(q)).tolist(),
        "C": np.asarray(leg.coriolis_matrix(q, v)).tolist(),
        "G": np.asarray(leg.gravity(q)).tolist(),
        "bias": np.asarray(leg.bias(q, v)).tolist(),
        "foot_position": np.asarray(leg.foot_position(q)).tolist(),
    }
    if a is not None:
        result["a"] = a.tolist()
        result["tau"] = np.asarray(leg.inverse_dynamics(q, v, a)).tolist()
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    with np.printoptions(precision=6, suppress=False, linewidth=120):
        print(f"{params.name} {args.side} leg ({args.backend}) at q = {q} rad, v = {v} rad/s")
        for key, unit in (
            ("M", "kg·m²"),
            ("C", "N·m·s"),
            ("G", "N·m"),
            ("bias", "N·m"),
            ("foot_position", "m"),
            ("tau", "N·m"),
        ):
            if key in result:
                print(f"{key} [{unit}] =\n{np.array(result[key])}")
    return 0


def _gait(args: argparse.Namespace):
    """The gait the options ask for."""
    from ..sim.gait import GaitTrajectory

    if args.gait is None:
        kwargs = {} if args.cycle is None else {"cycle_duration": args.cycle}
        return GaitTrajectory.paper(butterworth=args.butterworth, **kwargs)
    return GaitTrajectory.from_csv(
        args.gait, units=args.gait_units, cycle_duration=args.cycle, butterworth=args.butterworth
    )


def check_out(path: str | os.PathLike, what: str = "--out") -> Path:
    """An output folder that can be written, checked before any run.

    Raises:
        ParameterError: The path is a file, a name in it is too long, or its nearest
            existing folder cannot be written.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ParameterError(what, str(out), "a folder (this path is a file)")
    for part in out.parts:
        if len(os.fsencode(part)) > 255:
            raise ParameterError(what, f"{part[:40]}…", "folder names of at most 255 bytes")
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ParameterError(what, str(out), f"a path inside a folder ({existing} is a file)")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ParameterError(what, str(out), f"a folder you can write ({existing} is not)")
    return out


def _window(args: argparse.Namespace, duration: float, period: float) -> tuple[float, tuple]:
    """The metrics window of a run, checked before it starts; warnings go to stderr."""
    from ..results.metrics import metrics_window

    settle, warnings_ = metrics_window(duration, period, args.settle)
    for text in warnings_:
        print(f"prlle {args.command}: warning: {text}", file=sys.stderr)
    return settle, warnings_


def _unchanged(out: Path) -> str:
    return f"nothing was written; {out} is as it was"


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..results.metrics import passive_metrics
    from ..results.plots import figure6
    from ..sim.passive import Disturbance, simulate_passive

    out = check_out(args.out)
    args.kept = _unchanged(out)
    params = _source(args)
    gait = _gait(args)
    settle, notes = _window(args, args.duration, gait.period)
    disturbance = Disturbance(seed=args.seed) if args.disturbance else None
    result = simulate_passive(
        params,
        gait=gait,
        plant=args.plant,
        duration=args.duration,
        dt=args.dt,
        kp=args.kp,
        kd=args.kd,
        disturbance=disturbance,
        progress=sys.stderr.isatty(),
    )
    metrics = passive_metrics(result, settle, notes)
    with replace_folder(out, owned=owned_by_simulate) as tmp:
        result.write_into(tmp, fmt=args.format)
        write_file(tmp / "metrics.json", to_json(metrics.to_json()))
        if not args.no_plots:
            figure6(result, tmp)
    rms = metrics.rms_tracking_error_deg
    for side in SIDES:
        row = ", ".join(f"{j} {rms[side][j]:.4f}" for j in ACTUATED_JOINTS)
        print(f"{side} RMS tracking error [deg]: {row}")
    print(f"wrote {out}")
    return 0


def _assist_levels(text: str) -> list[float]:
    from ..sim.active import check_assist

    levels = []
    for part in str(text).split(","):
        if part.strip():
            levels.append(check_assist(part.strip()))
    if not levels:
        raise ParameterError("assist", text, "one or more fractions in [0, 1], e.g. 0,0.3,0.6")
    if len(set(levels)) != len(levels):
        raise ParameterError("assist", text, "each level once (a repeated level would overwrite)")
    return levels


def _cmd_simulate_active(args: argparse.Namespace) -> int:
    from ..results.metrics import active_metrics, level_key, levels_metrics
    from ..results.plots import figure7
    from ..sim.active import simulate_active
    from ..sim.actuator import ActuatorModel
    from ..sim.compliant import BraceCompliance
    from ..sim.misalignment import parse_misalignment

    out = check_out(args.out)
    args.kept = _unchanged(out)
    levels = _assist_levels(args.assist)
    offsets = parse_misalignment(args.misalignment)
    compliance = BraceCompliance(
        translational_stiffness=args.translational_stiffness,
        rotational_stiffness=args.rotational_stiffness,
        translational_damping=args.translational_damping,
        rotational_damping=args.rotational_damping,
    )
    actuator_model = ActuatorModel(time_constant=args.time_constant)
    params = _source(args)
    gait = _gait(args)
    settle, notes = _window(args, args.duration, gait.period)
    results = []
    for level in levels:
        result = simulate_active(
            params,
            level,
            gait=gait,
            plant=args.plant,
            braces=args.braces,
            actuator=args.actuator,
            actuator_model=actuator_model,
            compliance=compliance,
            misalignment=offsets,
            duration=args.duration,
            dt=args.dt,
            kp=args.kp,
            kd=args.kd,
            progress=sys.stderr.isatty(),
        )
        results.append(result)
    with replace_folder(out, owned=owned_by_simulate) as tmp:
        if len(results) == 1:
            metrics = active_metrics(results[0], settle, notes)
            results[0].write_into(tmp, fmt=args.format)
            per_level = {level_key(levels[0]): metrics}
        else:
            metrics = levels_metrics(results, settle, notes)
            per_level = dict(metrics.levels)
            for result in results:
                key = level_key(result.metadata["assist"])
                (tmp / f"assist_{key}").mkdir()
                result.write_into(tmp / f"assist_{key}", fmt=args.format)
                write_file(
                    tmp / f"assist_{key}" / "metrics.json", to_json(per_level[key].to_json())
                )
        write_file(tmp / "metrics.json", to_json(metrics.to_json()))
        if not args.no_plots:
            figure7(results, tmp)
    for key, m in per_level.items():
        power = m.peak_actuator_power_w["right"]
        row = ", ".join(f"{j} {power[j]:.2f}" for j in ACTUATED_JOINTS)
        print(f"assist {key}: right peak actuator power [W]: {row}")
    if len(results) > 1:
        red = metrics.comparison.child_torque_max_reduction_pct
        for key in list(red)[1:]:
            row = ", ".join(f"{j} {red[key]['right'][j]:.1f}" for j in ACTUATED_JOINTS)
            print(f"assist {key}: right child max-torque reduction [%]: {row}")
    print(f"wrote {out}")
    return 0


def _check_fits(sources: list, progress: bool) -> None:
    """Build every child's parameter set once, so a child the device cannot fit fails first."""
    from tqdm import tqdm

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaRepairWarning)
        for source in tqdm(sources, desc="fit checks", unit="child", disable=not progress):
            parameter_set(source)


def _device_record(path: str | None) -> dict | None:
    """The ``--device`` file's path and SHA-256, recorded in the sweep's specification."""
    import hashlib

    if path is None:
        return None
    file = Path(path)
    if not file.is_file():
        raise ParameterError("device", path, "a device file that exists")
    return {"path": str(file.resolve()), "sha256": hashlib.sha256(file.read_bytes()).hexdigest()}


def _cmd_sweep(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from ..model.population import draw_population, fit_population, parse_population
    from ..results.summary import read_children
    from ..sim.fastpath import check_solver
    from ..sim.gait import GaitTrajectory
    from ..sim.misalignment import parse_misalignment
    from ..studies.population_sweep import make_gait, population_sweep, sweep_spec

    out = check_out(args.out)
    args.kept = _unchanged(out)
    levels = _assist_levels(args.assist)
    make_gait(args.gait)
    check_solver(args.solver)
    device = _device_record(args.device)
    subjects = args.subjects
    if subjects is None and not args.children and not args.population:
        subjects = "girl8,boy10,boy12"
    names = [s.strip() for s in (subjects or "").split(",") if s.strip()]
    valid = (*PUBLISHED_SETS, *PRESETS)
    for name in names:
        if name not in valid:
            raise ParameterError("subjects", name, f"names from {', '.join(valid)}")
    sources: list = list(names)
    listed = read_children(args.children) if args.children else []
    sources += listed
    population = parse_population(args.population) if args.population else None
    unfit = []
    if population is not None:
        drawn, unfit = draw_population(population)
        fits, unfit_device = fit_population(drawn)
        unfit = sorted(unfit + unfit_device, key=lambda u: u.name)
        sources += fits
    if not sources:
        raise ParameterError("subjects", args.subjects, "at least one set, preset or --children")
    settle, notes = _window(args, args.duration, GaitTrajectory.paper().period)
    _check_fits(names + listed, progress=sys.stderr.isatty() or len(listed) > 100)
    misalignment = parse_misalignment(args.misalignment)
    kwargs = {
        "plant": args.plant,
        "braces": args.braces,
        "actuator": args.actuator,
        "misalignment": misalignment,
        "duration": args.duration,
        "solver": args.solver,
    }
    if device is not None:
        print(
            "prlle sweep: note: --device is recorded in sweep.json; device files take effect "
            "when they land (issue 14), until then the paper's device is simulated",
            file=sys.stderr,
        )
    spec = sweep_spec(
        subjects=names,
        children=[asdict(c) for c in listed],
        population=population.text() if population else None,
        gait=args.gait,
        device=device,
        assist=levels,
        plant=args.plant,
        braces=args.braces,
        actuator=args.actuator,
        misalignment=misalignment,
        duration=args.duration,
        settle=settle,
        solver=args.solver,
    )
    children = [(s if isinstance(s, str) else s.name, s) for s in sources]
    runs_csv = out / "runs.csv"

    def kept(done: int, total: int) -> None:
        args.kept = (
            f"{done} of {total} runs done in {runs_csv}; the same command continues the sweep"
        )

    rows = population_sweep(
        children,
        levels,
        kwargs,
        settle,
        out,
        spec,
        gait=args.gait,
        unfit=unfit,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=sys.stderr.isatty(),
        plots=not args.no_plots,
        on_progress=kept,
        save_runs=out / "runs" if args.save_runs else None,
    )
    for level in levels:
        mine = [r for r in rows if r["assist"] == level]
        power = np.array([r["right.knee.peak_mechanical_power_w"] for r in mine])
        torque = np.array([r["right.knee.peak_torque_nm"] for r in mine])
        print(
            f"C={level:<4g} {len(mine)} runs  right knee peak power P50 "
            f"{np.percentile(power, 50):6.2f} W, P95 {np.percentile(power, 95):6.2f} W; "
            f"peak torque P50 {np.percentile(torque, 50):6.2f} N·m, "
            f"P95 {np.percentile(torque, 95):6.2f} N·m"
        )
    if population is not None:
        print(
            f"{len(unfit)} of {population.n} drawn children are outside the charts or the "
            "device and not simulated (listed in summary.csv)"
        )
    print(f"wrote {runs_csv} ({len(rows)} rows) and {out / 'summary.csv'}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..studies.reproduce import Settings, reproduce

    out = check_out(args.out)
    args.kept = _unchanged(out)
    parts = tuple(p.strip() for p in args.parts.split(",") if p.strip())
    if not parts or any(part not in ("passive", "active") for part in parts):
        raise ParameterError("parts", args.parts, "passive, active or passive,active")
    settings = Settings(
        quick=args.quick,
        kp=args.kp,
        workers=args.workers,
        scheduler=args.scheduler,
        parts=parts,
    )
    outcome = reproduce(args.out, settings, progress=sys.stderr.isatty())
    for part, seconds in outcome.part_times.items():
        print(f"{part:>8}: {seconds:7.2f} s")
    print(f"wrote {outcome.report_paths[0]} and {outcome.report_paths[1]}")
    return 0


_SOURCE_OPTIONS = ("params", "subject", "age", "sex", "height", "mass")


def add_view_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``prlle view``'s own options (the model source options are the CLI's)."""
    parser.add_argument("--result", help="a saved run (directory) to play as an animation")
    parser.add_argument(
        "--port",
        type=int,
        default=DEFAULT_PORT,
        help=f"web server port (default {DEFAULT_PORT}; 0: any free port)",
    )
    parser.add_argument(
        "--host", default=DEFAULT_HOST, help=f"address to listen on (default {DEFAULT_HOST})"
    )
    parser.add_argument("--open", action="store_true", help="open the page in a web browser")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="playback speed, 1 = real time (default 1)"
    )
    parser.add_argument(
        "--force-scale",
        type=float,
        default=None,
        help=f"brace-force arrow length per force [m/N] (default: longest arrow {0.25:g} m)",
    )


def _cmd_view(args: argparse.Namespace) -> int:
    """Run ``prlle view``: serve until Ctrl-C, then return 0.

    With ``--result`` and no model option given, the run's own parameter set is drawn when its
    metadata names one.
    """
    from ..sim.result import SimulationResult
    from .viewer import params_from_result, serve

    params = _source(args)
    result = None
    label = ""
    if getattr(args, "result", None):
        result = SimulationResult.load(args.result)
        label = str(Path(args.result))
        explicit = any(getattr(args, k, None) is not None for k in _SOURCE_OPTIONS)
        if not explicit:
            params = params_from_result(result.metadata, getattr(args, "strict", False)) or params
    try:
        serve(
            params,
            result=result,
            host=getattr(args, "host", DEFAULT_HOST),
            port=getattr(args, "port", DEFAULT_PORT),
            speed=getattr(args, "speed", 1.0),
            force_scale=getattr(args, "force_scale", None),
            open_browser=getattr(args, "open", False),
            label=label,
        )
    except KeyboardInterrupt:  # Ctrl-C while loading
        pass
    return 0


def _add_run_options(p: argparse.ArgumentParser, dt_default: float | None, dt_help: str) -> None:
    """The options every ``simulate`` scenario shares: gait, time, gains and output."""
    p.add_argument(
        "--gait", default=None, help="a CSV of joint angles over one cycle (default: the paper's)"
    )
    p.add_argument("--gait-units", choices=("auto", "deg", "rad"), default="auto")
    p.add_argument("--cycle", type=float, default=None, help="gait cycle duration [s]")
    p.add_argument(
        "--butterworth", action="store_true", help="the paper's zero-lag 1.5 Hz low-pass"
    )
    p.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=dt_default, help=dt_help)
    p.add_argument("--kp", type=float, default=25.0, help="proportional gain [1/s²]")
    p.add_argument("--kd", type=float, default=None, help="derivative gain [1/s] (default 2√kp)")
    p.add_argument("--format", choices=("csv", "parquet"), default="csv")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--out", required=True, help="output directory")


SETTLE_HELP = (
    "metrics use t ≥ settle [s] (default: after the first gait cycle; the window must hold "
    "a whole cycle)"
)
#: Options that take comma-separated numbers, which may start with a minus sign.
LIST_OPTIONS = ("--q", "--v", "--a", "--assist", "--misalignment")
_NUMBER_LIST = re.compile(r"-[0-9.]")


def _join_negative_lists(argv: Sequence[str]) -> list[str]:
    """``--q -0.5,0,…`` → ``--q=-0.5,0,…``, so argparse does not take the value for an option."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        if args[i] in LIST_OPTIONS and i + 1 < len(args) and _NUMBER_LIST.match(args[i + 1]):
            out.append(f"{args[i]}={args[i + 1]}")
            i += 2
            continue
        out.append(args[i])
        i += 1
    return out


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that every temporary file is removed."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated


def build_parser() -> argparse.ArgumentParser:
    """The ``prlle`` argument parser."""
    parser = _Parser(prog="prlle", description=__doc__)
    parser.add_argument("--version", action="version", version=f"prlle-pin {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("urdf", help="write a generated URDF")
    _add_source(p)
    p.add_argument("--kind", choices=KINDS, default="lumped")
    p.add_argument("--out", help="output file (written atomically); stdout if omitted")
    p.add_argument(
        "--all",
        action="store_true",
        help="every published set and preset in every kind, as {set}_{kind}.urdf in --out "
        "(default: the checkout's urdf/)",
    )
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("export", help="write the model for MuJoCo, OpenSim or biorbd")
    _add_source(p)
    p.add_argument("--format", choices=("mjcf", "osim", "biomod"), required=True)
    p.add_argument("--kind", choices=KINDS, default="coupled")
    p.add_argument("--out", required=True, help="output file (written atomically)")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("info", help="the subject, the fitted device and every link")
    _add_source(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("query", help="M, C, G, bias (and τ with --a) at one state")
    _add_source(p)
    p.add_argument("--side", choices=SIDES, default="right")
    p.add_argument("--q", required=True, help="joint angles q1,…,q5 [rad]")
    p.add_argument("--v", help="joint velocities [rad/s] (default 0)")
    p.add_argument("--a", help="joint accelerations [rad/s²]: also print τ")
    p.add_argument("--backend", choices=("pinocchio", "dh"), default="pinocchio")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_query)

    p = sub.add_parser("simulate", help="run a scenario and write its result, metrics and figures")
    scenarios = p.add_subparsers(dest="scenario", required=True, parser_class=_Parser)
    p = scenarios.add_parser("passive", help="the exoskeleton supplies every torque (Section 4.1)")
    _add_source(p)
    p.add_argument(
        "--plant",
        choices=PLANTS,
        default="lumped",
        help="lumped (Simulink model) or coupled (child + device + braces)",
    )
    p.add_argument(
        "--disturbance", action="store_true", help="white noise on the right leg, 15-20 s"
    )
    p.add_argument("--seed", type=int, default=23341, help="seed of the disturbance")
    _add_run_options(p, dt_default=0.01, dt_help="RK4 step [s]")
    p.add_argument("--settle", type=float, default=None, help=SETTLE_HELP)
    p.set_defaults(func=_cmd_simulate)

    p = scenarios.add_parser(
        "active", help="the exoskeleton supplies C·τ_CTC, the child the rest (Section 4.2)"
    )
    _add_source(p)
    p.add_argument(
        "--assist", required=True, help="assist fraction(s) C in [0, 1]: 0.3 or 0,0.3,0.6"
    )
    p.add_argument("--plant", choices=PLANTS, default="coupled", help="default coupled")
    p.add_argument(
        "--braces", choices=BRACES, default=None, help="rigid (6D welds, default) or compliant"
    )
    p.add_argument(
        "--actuator", choices=ACTUATORS, default="ideal", help="ideal (τ_exo = τ_ref) or pid"
    )
    p.add_argument("--time-constant", type=float, default=0.01, help="actuator lag [s]")
    p.add_argument(
        "--misalignment",
        default=None,
        help="joint=offset [m] pairs, e.g. hip_frontal=0.02,knee=0.01",
    )
    p.add_argument("--translational-stiffness", type=float, default=5.0e3, help="[N/m]")
    p.add_argument("--rotational-stiffness", type=float, default=50.0, help="[N·m/rad]")
    p.add_argument("--translational-damping", type=float, default=50.0, help="[N·s/m]")
    p.add_argument("--rotational-damping", type=float, default=0.5, help="[N·m·s/rad]")
    _add_run_options(p, dt_default=None, dt_help="RK4 step [s] (default 0.01, shorter if needed)")
    p.add_argument("--settle", type=float, default=None, help=SETTLE_HELP)
    p.set_defaults(func=_cmd_simulate_active)

    p = sub.add_parser(
        "sweep", help="active runs for many children and assist levels; summary.csv and a plot"
    )
    p.add_argument(
        "--subjects",
        default=None,
        help="sets or presets (default girl8,boy10,boy12 without --children or --population)",
    )
    p.add_argument(
        "--population",
        default=None,
        help='children drawn from the CDC 2000 charts, e.g. "age=8-12,n=1000,sex=both,seed=1"',
    )
    p.add_argument("--gait", default="paper", help="the gait every run walks (default paper)")
    p.add_argument(
        "--device", default=None, help="a device file (recorded; applied once device files land)"
    )
    p.add_argument(
        "--solver",
        default="auto",
        choices=("auto", "full", "fast"),
        help="auto: rigid aligned braces by the lumped shortcut; full: the constrained plant",
    )
    p.add_argument("--children", help="a CSV of children: name,age,sex,height [m],mass [kg]")
    p.add_argument("--assist", default="0,0.3,0.6", help="assist fractions (default 0,0.3,0.6)")
    p.add_argument("--plant", choices=PLANTS, default="coupled", help="default coupled")
    p.add_argument(
        "--braces", choices=BRACES, default=None, help="rigid (6D welds, default) or compliant"
    )
    p.add_argument(
        "--actuator", choices=ACTUATORS, default="ideal", help="ideal (τ_exo = τ_ref) or pid"
    )
    p.add_argument("--misalignment", default=None, help="joint=offset [m] pairs")
    p.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    p.add_argument("--settle", type=float, default=None, help=SETTLE_HELP)
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--scheduler", default=None, help="dask (a local cluster) or tcp://host:port")
    p.add_argument("--save-runs", action="store_true", help="also save every run under runs/")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--out", required=True, help="output directory (a rerun continues a sweep)")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "reproduce", help="rerun the paper's experiments; write report.md/.html and every run"
    )
    p.add_argument("--out", default="reproduction", help="output directory (default reproduction)")
    p.add_argument(
        "--quick", action="store_true", help="13-s active runs (metrics after 3 s), for CI"
    )
    p.add_argument("--kp", type=float, default=25.0, help="controller gain K_p [1/s²]")
    p.add_argument("--workers", type=int, default=1, help="processes for the runs (default 1)")
    p.add_argument(
        "--parts", default="passive,active", help="which scenarios to run (default passive,active)"
    )
    p.add_argument(
        "--scheduler", default=None, help="dask (a local cluster) or a tcp://host:port address"
    )
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("view", help="show the model and play a saved run in the browser")
    _add_source(p)
    add_view_arguments(p)
    p.set_defaults(func=_cmd_view)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    0 success; 2 bad input (one line naming the field, the value and what is allowed); 3 a
    missing optional dependency (the line names the extra to install); 130 Ctrl-C and 143
    SIGTERM (one line saying what was kept); 1 an operating-system error.
    """
    parser = build_parser()
    args = parser.parse_args(_join_negative_lists(sys.argv[1:] if argv is None else argv))
    args.kept = "nothing was written"
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return int(args.func(args) or 0)
    except Terminated:
        print(f"prlle {args.command}: stopped by SIGTERM; {args.kept}", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"prlle {args.command}: interrupted (Ctrl-C); {args.kept}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `prlle info | head`: the reader has gone, not an error
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except MissingDependencyError as exc:
        print(f"prlle {args.command}: error: {exc}", file=sys.stderr)
        return 3
    except PrlleError as exc:
        print(f"prlle {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"prlle {args.command}: error: {exc}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())

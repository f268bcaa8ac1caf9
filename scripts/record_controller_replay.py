"""Record what the controller commands on every shipped scenario, on variants that reach every
strategy, estimator and safe state, and on a short soak: ``tests/golden/controller_replay.npz``.

    python scripts/record_controller_replay.py            # rewrite the file
    python scripts/record_controller_replay.py --new      # add the cases it does not hold, keep the others

Per controller and cycle: the commanded torques (float64), the mode and the fault, and a CRC-32 of
the measurement it was computed from. ``tests/test_controller_replay.py`` runs the same cases
again with every controller's command replaced by the recorded one, so that the twin (and the
soak's orchestration) see exactly the recorded run and regenerate the same measurements (the CRC
says where they do not: a changed twin, not a changed controller); it asserts that the controller
under test computes the recorded torques (within 1e-9 Nm), modes, faults, detection and decisions.
The controller's behaviour is pinned while its implementation moves. After an intended change of
behaviour, run this script and say in the commit what changed and why.
"""

from __future__ import annotations

import argparse
import json
import sys
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from parasafe.control.controller import Controller
from parasafe.control.modes import MODE_LIST
from parasafe.experiments.build import build
from parasafe.experiments.presets import with_preset
from parasafe.experiments.scenario import library, load_scenario
from parasafe.studies.soak import Soak, SoakSettings

OUT = Path(__file__).resolve().parents[1] / "tests" / "golden" / "controller_replay.npz"

# (label, scenario, preset, overrides: scenario keys in file units): beyond the shipped library, every
# strategy, estimator, the paper's configuration, lost frames, and the supervisor's safe states
VARIANTS: list[tuple[str, str, str | None, dict]] = [
    *[
        (f"paper/platform_collision_0.25/{s}", "platform_collision_0.25", "paper", {"controller.reaction.strategy": s})
        for s in ("retraction", "zero_g")
    ],
    ("paper/platform_collision_0.4", "platform_collision_0.4", "paper", {"controller.reaction.strategy": "retraction"}),
    *[
        (f"paper/clamping_chain1_0.05/{s}", "clamping_chain1_0.05", "paper", {"controller.reaction.strategy": s})
        for s in ("retraction", "structure_opening", "retraction+structure_opening")
    ],
    *[
        (f"clamping_chain1_0.05/{s}", "clamping_chain1_0.05", None, {"controller.reaction.strategy": s})
        for s in ("zero_g", "retraction", "structure_opening", "retraction+structure_opening", "elbow_opening")
    ],
    *[
        (f"link2_collision_chain2_0.4/{e}", "link2_collision_chain2_0.4", None, {"controller.estimator.kind": e})
        for e in ("kalman", "momentum")
    ],
    ("free_motion_0.42/drop_10%", "free_motion_0.42", None, {"twin.bus.drop_rate": 0.1}),
    ("platform_collision_0.4/delay_2", "platform_collision_0.4", None, {"twin.bus.delay_cycles": 2}),
]
SOAK = {"minutes": 0.15, "seed": 0}  # ~10 episodes, with and without contact


def measurement_crc(m) -> int:
    """CRC-32 of what a measurement carries (time, counter, encoders, torques, IMU sample)."""
    parts = [np.array([m.t, m.seq], float), m.qa, m.qp, m.tau]
    if m.imu is not None:
        parts += [np.array([m.imu.t, m.imu.seq], float), m.imu.acc, m.imu.gyro]
    return zlib.crc32(np.concatenate([np.asarray(p, float) for p in parts]).tobytes())


@contextmanager
def stepping(hook):
    """``Controller.step`` of every controller replaced by ``hook(original_step, controller, meas)``."""
    original = Controller.step
    Controller.step = lambda ctl, meas: hook(original, ctl, meas)  # type: ignore[method-assign]
    try:
        yield
    finally:
        Controller.step = original  # type: ignore[method-assign]


def cases() -> list[tuple[str, dict]]:
    """(label, spec) of every recorded case; ``run_case(spec)`` runs it."""
    out = [(name, {"scenario": name, "preset": None, "overrides": {}}) for name in sorted(library())]
    out += [(label, {"scenario": n, "preset": p, "overrides": o}) for label, n, p, o in VARIANTS]
    return out + [("soak", {"soak": SOAK})]


def run_case(spec: dict) -> None:
    """One recorded case, run as the package runs it (``build(scenario, overrides).run()``, or the soak)."""
    if "soak" in spec:
        Soak(SoakSettings(**spec["soak"])).run()
        return
    sc = load_scenario(spec["scenario"])
    sc = with_preset(sc, spec["preset"]) if spec["preset"] else sc
    build(sc, spec["overrides"], warn=False).run()


def events(ctl: Controller) -> dict:
    ev = ctl.events
    cls = ev.classification
    return {
        "detection_s": ev.detection_s,
        "detection_path": ev.detection_path,
        "reaction_start_s": ev.reaction_start_s,
        "reaction": ev.reaction,
        "decided_as": ev.decided_as,
        "decided_chain": ev.decided_chain,
        "classified_as": None if cls is None else ("clamping" if cls.clamping else "collision"),
        "classified_chain": None if cls is None else cls.chain,
        "zero_g_s": ev.zero_g_s,
        "releases": ev.releases,
        "release_s": ev.release_s,
        "fault": None if ctl.supervisor.reason is None else str(ctl.supervisor.reason),
        "fault_s": ctl.supervisor.trip_s,
    }


ARRAYS = ("crc", "tau", "mode", "fault")


def kept_recordings(keep_all_but: set[str]) -> dict[str, list[tuple[dict, dict]]]:
    """label -> [(index entry, arrays), ...] of the cases in the existing file whose spec is unchanged,
    except the labels ``keep_all_but`` (to be recorded again)."""
    if not OUT.is_file():
        return {}
    old = np.load(OUT)
    specs = dict(cases())
    out: dict[str, list[tuple[dict, dict]]] = {}
    for r in json.loads(str(old["index"])):
        label = r["label"]
        spec = {k: v for k, v in r.items() if k not in ("key", "case", "label", "events")}
        if label in keep_all_but or specs.get(label) != spec:
            continue
        out.setdefault(label, []).append((r, {a: old[f"{r['key']}/{a}"] for a in ARRAYS}))
    return out


def record(keep: dict[str, list[tuple[dict, dict]]] | None = None) -> dict[str, np.ndarray]:
    """Every case, recorded; those in ``keep`` (``kept_recordings``) copied from the existing file."""
    runs: list[dict] = []
    arrays: dict[str, np.ndarray] = {}
    all_cases = cases()
    for i, (label, spec) in enumerate(all_cases):
        if keep and label in keep:
            for j, (entry, arr) in enumerate(keep[label]):
                key = f"{i:02d}.{j:02d}"
                arrays.update({f"{key}/{a}": v for a, v in arr.items()})
                runs.append({**entry, "key": key, "case": i})
            continue
        print(f"[{i + 1}/{len(all_cases)}] {label}", file=sys.stderr)
        controllers: list[Controller] = []
        rows: dict[int, list] = {}

        def hook(step, ctl, meas, controllers=controllers, rows=rows):
            cmd = step(ctl, meas)
            if id(ctl) not in rows:
                controllers.append(ctl)
                rows[id(ctl)] = []
            rows[id(ctl)].append((measurement_crc(meas), cmd))
            return cmd

        with stepping(hook):
            run_case(spec)
        for j, ctl in enumerate(controllers):
            key = f"{i:02d}.{j:02d}"
            r = rows[id(ctl)]
            arrays[f"{key}/crc"] = np.array([c for c, _ in r], np.uint32)
            arrays[f"{key}/tau"] = np.array([cmd.tau for _, cmd in r], float)
            arrays[f"{key}/mode"] = np.array([MODE_LIST.index(cmd.mode) for _, cmd in r], np.int8)
            arrays[f"{key}/fault"] = np.array([cmd.fault or "" for _, cmd in r])
            runs.append({"key": key, "case": i, "label": label, **spec, "events": events(ctl)})
    arrays["index"] = np.array(json.dumps(runs))
    return arrays


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--new",
        action="store_true",
        help="record only the cases the file does not hold (a new shipped scenario) and those given with --again; "
        "keep the others as recorded",
    )
    ap.add_argument("--again", nargs="*", default=[], metavar="LABEL", help="with --new: record these cases again")
    args = ap.parse_args()
    data = record(kept_recordings(set(args.again)) if args.new else None)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, **data)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1e6:.1f} MB, {len(json.loads(str(data['index'])))} controllers)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

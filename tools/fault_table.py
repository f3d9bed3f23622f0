"""The fault table: success rate of a suite under each fault, with and without stall recovery.

    python tools/fault_table.py [--suite SUITE.yaml] [--jobs 2] [--out DIR] [--rendered]
                                [--only NAME ...]

Every scenario of the suite (default: examples/suites/khepera_paper_like_20.yaml) is run once
per fault setting below, with the scenario's stall recovery (``max_reselections`` as given)
and without it (``max_reselections: 0``), in projected mode; ``--rendered`` adds, in
rendered mode, the faults that are in the image (darker, blurred and noisy images, and the
occluder drawn into them) and a rendered baseline (with recovery only). Results go to
``DIR/<setting>_<recovery>/`` through the batch runner (so an interrupted table resumes), and
the table is printed as Markdown and written to ``DIR/fault_table.md``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

from pushviz_drake.evaluation.batch import run_batch, summarize
from pushviz_drake.evaluation.suite import load_suite
from pushviz_drake.scenario import replace

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class FaultSetting:
    name: str
    level: str
    mode: str
    faults: dict = field(default_factory=dict)
    #: Object fields changed (the heavier box).
    object: dict = field(default_factory=dict)
    #: Also run without recovery (the rendered baseline runs with it only: it is the
    #: evaluation's rendered subset, and the projected row gives the plain law's rate).
    plain: bool = True


#: The passing occluder, run in both modes.
OCCLUDER = {"occluder_width_px": 150.0, "occluder_speed_px_s": 100.0,
            "occluder_start_time": 20.0}
OCCLUDER_LEVEL = "150 px bar, 100 px/s, from 20 s"

SETTINGS = (
    FaultSetting("none", "-", "projected"),
    FaultSetting("pixel noise", "sigma 1 px", "projected", {"pixel_noise_px": 1.0}),
    FaultSetting("dropped frames", "30 %", "projected", {"drop_rate": 0.3}),
    FaultSetting("latency", "0.3 s", "projected", {"latency": 0.3}),
    FaultSetting("occluder", OCCLUDER_LEVEL, "projected", OCCLUDER),
    FaultSetting("low pusher friction", "0.4 (planned 0.6)", "projected",
                 {"pusher_friction": 0.4}),
    FaultSetting("heavier box", "5 kg (15 N of the robots' 16 N)", "projected",
                 object={"mass": 5.0}),
    FaultSetting("contact loss", "robot 0 off for 2 s at 20 s", "projected",
                 {"contact_loss_robot": 0, "contact_loss_start": 20.0,
                  "contact_loss_duration": 2.0}),
)
RENDERED_SETTINGS = (
    FaultSetting("none", "-", "rendered", plain=False),
    FaultSetting("image faults", "brightness 0.6, blur 1 px, noise 6 levels", "rendered",
                 {"brightness": 0.6, "blur_px": 1.0, "image_noise": 6.0}),
    # Rendered, the bar is drawn into the image (projected, it only hides the markers it
    # covers): the extractor sees what it does to the markers' edges.
    FaultSetting("occluder", OCCLUDER_LEVEL, "rendered", OCCLUDER),
)


def _slug(setting: FaultSetting) -> str:
    return f"{setting.mode}_{setting.name.replace(' ', '_')}"


def _apply(scenario, setting: FaultSetting, recovery: bool):
    s = replace(scenario, mode=setting.mode)
    for key, value in setting.faults.items():
        setattr(s.faults, key, value)
    for key, value in setting.object.items():
        setattr(s.object, key, value)
    if not recovery:
        s.controller.max_reselections = 0
    return s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", default=str(ROOT / "examples/suites/khepera_paper_like_20.yaml"))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="pushviz-out/fault_table")
    parser.add_argument("--rendered", action="store_true", help="add the rendered image faults")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME",
                        help="only these settings (by name, e.g. latency)")
    args = parser.parse_args(argv)
    suite_name, scenarios = load_suite(args.suite)
    settings = SETTINGS + (RENDERED_SETTINGS if args.rendered else ())
    if args.only:
        settings = tuple(s for s in settings if s.name in args.only)
    out = Path(args.out)
    rows = []
    for setting in settings:
        rates = {}
        for recovery in (True, False) if setting.plain else (True,):
            label = f"{_slug(setting)}_{'recovery' if recovery else 'plain'}"
            print(f"{setting.name} ({setting.level}, {setting.mode}), "
                  f"{'with' if recovery else 'without'} recovery", file=sys.stderr, flush=True)
            runs = [_apply(s, setting, recovery) for s in scenarios]
            report = run_batch(runs, out / label, jobs=args.jobs, progress=True, summary=False)
            rates[recovery] = summarize(report.records)
        rows.append((setting, rates[True], rates.get(False)))
    lines = [
        f"Suite `{suite_name}` ({len(scenarios)} scenarios); success = final error within the "
        "scenario's tolerances (2 cm, 2 deg).",
        "",
        "| fault | level | mode | success with recovery | re-selections (median) | "
        "success without recovery | stopped without recovery |",
        "|---|---|---|---|---|---|---|",
    ]
    for setting, with_recovery, plain in rows:
        without = (
            f"{plain['successes']}/{plain['scenarios']} ({100 * plain['success_rate']:.0f} %) | "
            f"{plain['stalled_or_stopped']}"
            if plain
            else "not run | -"
        )
        lines.append(
            f"| {setting.name} | {setting.level} | {setting.mode} | "
            f"{with_recovery['successes']}/{with_recovery['scenarios']} "
            f"({100 * with_recovery['success_rate']:.0f} %) | "
            f"{with_recovery['median_reselections']:.0f} | {without} |"
        )
    text = "\n".join(lines) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / "fault_table.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

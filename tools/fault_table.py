"""The fault table: success rate of a suite under each fault, with and without the feature filter
and latency compensation, on the planned runs.

    python tools/fault_table.py [--suite SUITE.yaml] [--first N] [--duration S] [--jobs 2]
                                [--out DIR] [--rendered] [--only NAME ...]
                                [--no-compare | --only-compare]

Every scenario of the suite (default: examples/suites/khepera_paper_like_20.yaml; ``--first
N``: its first N, e.g. 40 of the random 200) is run once per fault setting below with the
scenario's controller (the ``auto`` planner by default) for ``--duration`` seconds (300: a
planned run takes several legs), in projected mode; the settings whose fault the filter and
the compensation are for (the image's) are run again without them
(``controller.feature_filter: false``, ``latency_compensation: false``; not with
``--no-compare``; ``--only-compare``: only those). ``--rendered`` adds the image faults in
rendered mode. Results go to ``DIR/<setting>_<on|off>/`` through the batch runner (an
interrupted table resumes), and the table is printed as Markdown and written to
``DIR/fault_table.md``, each row's successes also as a share of the no-fault row's.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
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
    #: Also run without the feature filter and latency compensation (the faults in the
    #: image, which they are for; and the no-fault row, which they must not spoil).
    compare: bool = True


SETTINGS = (
    FaultSetting("none", "-", "projected"),
    FaultSetting("latency", "0.3 s", "projected", {"latency": 0.3}),
    FaultSetting("noisy, dropped frames", "corner noise 1 px, 20 % dropped", "projected",
                 {"pixel_noise_px": 1.0, "drop_rate": 0.2}),
    FaultSetting("low pusher friction", "0.4 (planned 0.6)", "projected",
                 {"pusher_friction": 0.4}, compare=False),
    FaultSetting("robot knocked off", "robot 0 off for 2 s at 20 s", "projected",
                 {"contact_loss_robot": 0, "contact_loss_start": 20.0,
                  "contact_loss_duration": 2.0}, compare=False),
    FaultSetting("heavier box", "5 kg (15 N of the robots' 16 N)", "projected",
                 object={"mass": 5.0}, compare=False),
)
RENDERED_SETTINGS = (
    FaultSetting("none", "-", "rendered"),
    FaultSetting("image faults", "brightness 0.6, blur 1 px, noise 6 levels", "rendered",
                 {"brightness": 0.6, "blur_px": 1.0, "image_noise": 6.0}),
    FaultSetting("latency", "0.3 s", "rendered", {"latency": 0.3}),
)


def _slug(setting: FaultSetting) -> str:
    name = setting.name.replace(" ", "_").replace(",", "")
    return f"{setting.mode}_{name}"


def _apply(scenario, setting: FaultSetting, filtered: bool, duration: float):
    s = replace(scenario, mode=setting.mode, duration=duration)
    for key, value in setting.faults.items():
        setattr(s.faults, key, value)
    for key, value in setting.object.items():
        setattr(s.object, key, value)
    if not filtered:
        s.controller.feature_filter = False
        s.controller.latency_compensation = False
    return s


def _cell(summary: dict | None) -> str:
    if summary is None:
        return "not run"
    return f"{summary['successes']}/{summary['scenarios']} ({100 * summary['success_rate']:.0f} %)"


def _share(summary: dict | None, reference: dict | None) -> str:
    if summary is None or not reference or not reference["successes"]:
        return "-"
    return f"{100 * summary['successes'] / reference['successes']:.0f} %"


def _stops(records: list[dict]) -> str:
    """How the failed runs ended, e.g. ``timeout 2, stopped (cannot move) 1``."""
    ends = Counter(
        r.get("termination") + (f" ({r['stop_reason']})" if r.get("termination") == "stopped"
                                else "")
        for r in records if not r.get("success"))
    return ", ".join(f"{end} {n}" for end, n in ends.most_common()) or "-"


def table(suite_name: str, count: int, duration: float, rows) -> str:
    """The Markdown table of ``rows`` ((setting, {filtered: (summary, records)}), ...)."""
    lines = [
        f"Suite `{suite_name}` ({count} scenarios, {duration:.0f} s each, the scenarios' own "
        "controller); success = final error within the scenario's tolerances (2 cm, 2 deg).",
        "",
        "| fault | level | mode | success | of no-fault | replans (median) | failed runs "
        "| success without filter and compensation | of no-fault |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    reference = {}
    for setting, runs in rows:
        if setting.name == "none":
            reference[setting.mode] = {k: v[0] for k, v in runs.items()}
    for setting, runs in rows:
        on, records = runs.get(True, (None, []))
        off = runs.get(False, (None, None))[0]
        ref = reference.get(setting.mode, {})
        replans = "-" if on is None else f"{on['median_replans']:.0f}"
        lines.append(
            f"| {setting.name} | {setting.level} | {setting.mode} | {_cell(on)} | "
            f"{_share(on, ref.get(True))} | {replans} | {_stops(records)} | "
            f"{_cell(off)} | {_share(off, ref.get(False))} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", default=str(ROOT / "examples/suites/khepera_paper_like_20.yaml"))
    parser.add_argument("--first", type=int, default=0, help="only the suite's first N scenarios")
    parser.add_argument("--duration", type=float, default=300.0, help="seconds per run")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="pushviz-out/fault_table")
    parser.add_argument("--rendered", action="store_true", help="add the rendered image faults")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME",
                        help="only these settings (by name, e.g. latency)")
    compare = parser.add_mutually_exclusive_group()
    compare.add_argument("--no-compare", action="store_true",
                         help="skip the runs without the filter and compensation")
    compare.add_argument("--only-compare", action="store_true",
                         help="only the runs without the filter and compensation (their "
                         "filtered twins measured already, e.g. into another --out)")
    args = parser.parse_args(argv)
    suite_name, scenarios = load_suite(args.suite)
    if args.first:
        scenarios = scenarios[: args.first]
        suite_name = f"{suite_name}, first {len(scenarios)}"
    settings = SETTINGS + (RENDERED_SETTINGS if args.rendered else ())
    if args.only:
        settings = tuple(s for s in settings if s.name in args.only)
    out = Path(args.out)
    rows = []
    for setting in settings:
        runs = {}
        variants = (True, False) if setting.compare and not args.no_compare else (True,)
        if args.only_compare:
            variants = (False,) if setting.compare else ()
        for filtered in variants:
            label = f"{_slug(setting)}_{'on' if filtered else 'off'}"
            print(f"{setting.name} ({setting.level}, {setting.mode}), "
                  f"{'with' if filtered else 'without'} filter and compensation",
                  file=sys.stderr, flush=True)
            batch = [_apply(s, setting, filtered, args.duration) for s in scenarios]
            report = run_batch(batch, out / label, jobs=args.jobs, progress=True, summary=False)
            summary = summarize(report.records)
            replans = [r.get("replans") or 0 for r in report.records]
            summary["median_replans"] = sorted(replans)[len(replans) // 2] if replans else 0
            runs[filtered] = (summary, report.records)
        rows.append((setting, runs))
    text = table(suite_name, len(scenarios), args.duration, rows)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fault_table.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Tables of BENCHMARKS.md that tools/benchmark.py writes from its measurements: the headline
against the targets, the runs against their parts, the batches."""

from __future__ import annotations

#: Issue targets on the machine BENCHMARKS.md names (2026-12-14 run); on another machine the
#: same factors over the previous code, compared through the gauge.
TARGETS = {
    "projected": 25.0,
    "kinematic": 5000.0,
    "rendered": 1.8,
    "rendered_overhead": 1.3,
    "suite200_s": 300.0,
}


def _over(value: float, machine: dict) -> str:
    """``value`` over the plant gauge and over the NumPy gauge."""
    return (f"{value / machine['plant']['per_wall']:.3g} "
            f"| {value / machine['numpy']['per_wall']:.3g}")


def headline_lines(by_mode: dict, rendered: dict, replay: dict, suite200: dict | None,
                   machine: dict) -> list[str]:
    """The figures the targets are about, each with its target and over the gauge."""
    t = TARGETS
    rows = [
        ("projected Fig. 12, real-time factor", f"{by_mode['projected']['rtf']:.2f}",
         f">= {t['projected']:g}", _over(by_mode["projected"]["rtf"], machine)),
        ("kinematic Fig. 12, real-time factor", f"{by_mode['kinematic']['rtf']:.0f}",
         f">= {t['kinematic']:g}", _over(by_mode["kinematic"]["rtf"], machine)),
        (f"rendered Fig. 12 ({rendered['resolution']}, {rendered['rate_hz']:g} Hz), real-time "
         "factor", f"{rendered['rtf']:.2f}", f">= {t['rendered']:g}",
         _over(rendered["rtf"], machine)),
        ("rendered run / (frames x render-only frame)", f"{rendered['overhead']:.2f}",
         f"<= {t['rendered_overhead']:g}", "- | -"),
        ("full projected run / plant replaying its commands", f"{replay['ratio']:.2f}",
         "-", "- | -"),
    ]
    if suite200 is not None:
        rows.append(("random 200 projected suite, 2 workers (s)", f"{suite200['wall']:.0f}",
                     f"< {t['suite200_s']:g}",
                     _over(60.0 * 200 / suite200["wall"], machine) + " (per minute)"))
    lines = [
        "## Headline",
        "",
        "| figure | this run | target | over plant gauge | over NumPy gauge |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    lines += [
        "",
        "The targets hold on the machine of the 2026-12-14 run (Intel Xeon, 2 cores); on "
        "another machine compare the gauge columns with the previous run's.",
    ]
    return lines


def parts_lines(rendered: dict, replay: dict) -> list[str]:
    """The rendered run against the render cost, the projected run against the plant."""
    r, p = rendered, replay
    return [
        "## Runs against their parts (`tools/bench_parts.py`, each pair in one process)",
        "",
        "| run | wall (s) | part alone | part's time (s) | ratio | notes |",
        "|---|---|---|---|---|---|",
        f"| rendered Fig. 12, {r['frames']} frames | {r['wall']:.1f} | rendering one "
        f"{r['resolution']} frame: {r['render_ms']:.1f} ms wall ({r['render_cpu_ms']:.1f} ms "
        f"CPU; before and after the run differ by {r['render_ms_spread']:.1f} ms) "
        f"| {r['frames'] * 1e-3 * r['render_ms']:.1f} | {r['overhead']:.2f} "
        f"| parked: {'yes' if r['success'] else 'no'}, final error "
        f"{100 * r['position_error_m']:.2f} cm, {r['yaw_error_deg']:.3f} deg |",
        f"| projected Fig. 12, {p['sim']:.1f} s simulated | {p['full_wall']:.1f} | the plant "
        "and drive servos alone replaying the wheel commands of the run | "
        f"{p['replay_wall']:.1f} | {p['ratio']:.2f} | the replay's object ends "
        f"{1e3 * p['final_diff_m']:.1f} mm from the run's |",
        "",
        "Ratio: the run's wall time over its part's. Rendered: what the run costs beyond "
        "rendering (physics, extraction, control); projected: the controller side's cost "
        "(projected corners, features, selection, servo, adapter, loggers) over the physics.",
    ]


def batch_lines(batches: list[dict], suite200: dict | None, machine: dict) -> list[str]:
    """The batches' table: throughput, workers' peak memory, and throughput over the gauge."""
    lines = [
        "| mode | workers | scenarios | simulated (s) | wall (s) | scenarios / min "
        "| worker peak memory (MB) | parked | per min / plant gauge | per min / NumPy gauge |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for b in batches + ([suite200] if suite200 else []):
        label = b["mode"] + (" (random 200 suite)" if b is suite200 else "")
        lines.append(
            f"| {label} | {b['jobs']} | {b['scenarios']} | {b['sim']:.0f} | {b['wall']:.1f} "
            f"| {b['per_minute']:.1f} | {b['worker_peak_mb']:.0f} "
            f"| {b['successes']}/{b['scenarios']} | {_over(b['per_minute'], machine)} |"
        )
    lines += [
        "",
        "Target: the 200-scenario projected Khepera suite in under 5 minutes with 2 workers"
        + ("." if suite200 else " (its row only with `--suite200`)."),
    ]
    return lines

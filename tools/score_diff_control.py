"""Score ``diff-control`` against the simulator's ground truth (issue 6's bar).

Simulates held-out Pepper recordings (seeds never used for training) with injected events
(interference on a grip and a slick floor, skipped commands, collisions) and clean ``script``
recordings, runs `proprio_logs.analyze.diff_control` on each, and compares with the truth:

* truth events: maximal runs where ``/ground_truth/activity`` (what the body did) differs from
  the commanded activity for at least 1 s; onset = start. (The ground truth calls a ramping-up
  body "standing" for up to ~0.5 s after each command: latency plus acceleration; that is a
  transition, not an event. The injected events last 3 s or more.)
* an event is found when a reported deviation starts within ``--tolerance`` (0.5 s) of its onset;
  for an event during an injected drag or push, the onset is the force's start (the body changes
  its activity only once the force overcomes its wheels' grip; the deviation begins with the
  force), and the deviation must overlap the event;
* a false alarm is a reported deviation that overlaps no truth event and not the injected drag or
  push (a sideways push the body's dominant direction hides from the truth's labels; on clean
  recordings: any).

Also runs on ``sample_logs/*.mcap`` (when present) and lists what each shows.

    .venv/bin/python tools/score_diff_control.py [--model M] [--out DIR] [--json FILE] [--no-physical]
        [--randomise] [--only SCENARIO,...] [--clean N] [--more N] [--more-from SEED] [--clean-from SEED]

``--more N`` adds N seeds of each event scenario (drags, pushes, collisions, skipped commands;
seeds from 7201, 10 apart per scenario: never tuned on).
``--randomise`` simulates every recording with domain randomisation (``Realism(randomise=True)``,
unit ``seed % 7 + 1``: another body, sensors, floor and timing each), the same seeds otherwise.

``--dev`` runs the development seeds (9501-9553 events, 9601-9602 clean), ``--test SEED`` a test
range (6 seeds per scenario from SEED, 8 clean from SEED + 100; never the development or the body
model's seeds, 9301-9499). The closing summary gives per true kind and scenario: found, right kind,
right direction (the force's for a drag or a push, ``standing`` for a collision or a skipped
command), onset within 0.3 s, and false alarms per hour over every recording scored.

Exit status 0 when the bar is met (every event found, no deviation on clean recordings).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

EVENT_SETS = [  # (scenario, floor, seed): 10 held-out recordings with events
    ("interference", "grip", 7001), ("interference", "grip", 7002), ("interference", "grip", 7003),
    ("interference", "slick", 7004), ("interference", "slick", 7005), ("interference", "slick", 7006),
    ("skipped-command", "grip", 7007), ("skipped-command", "grip", 7008),
    ("collision", "grip", 7009), ("collision", "grip", 7010),
    ("slick-interference", "slick", 7011), ("slick-interference", "slick", 7012), ("slick-interference", "slick", 7013),
    ("push", "grip", 7014), ("push", "grip", 7015), ("push", "grip", 7016),
]
CLEAN_SEEDS = list(range(7101, 7111))  # 10 held-out clean script recordings


def truth_events(path: Path, min_s: float = 1.0) -> list[tuple[int, int, str, str]]:
    """``(start_ns, end_ns, commanded, actual)`` runs where the ground truth differs from the command."""
    from proprio_logs.fusion.labels import labels_on_grid
    from proprio_logs.ingest import read_labels

    gt = read_labels(path, "/ground_truth/activity")
    cmd = read_labels(path, "/activity/commanded")
    t = np.arange(int(gt.t_ns[0]), int(gt.t_ns[-1]), 100_000_000, dtype=np.int64)
    g = labels_on_grid(gt, t)
    c = labels_on_grid(cmd, t)
    diff = np.array([a is not None and b is not None and a != b for a, b in zip(g, c)])
    out = []
    i = 0
    while i < len(t):
        if not diff[i]:
            i += 1
            continue
        j = i
        while j < len(t) and diff[j] and c[j] == c[i]:
            j += 1
        if (j - i) * 0.1 >= min_s - 1e-9:
            vals, counts = np.unique(np.asarray(g[i:j], dtype=str), return_counts=True)
            out.append((int(t[i]), int(t[j - 1]) + 100_000_000, str(c[i]), str(vals[np.argmax(counts)])))
        i = j
    return out


def score_one(path: Path, model: Path | None, tolerance_s: float, physical: bool = True, body: Path | None = None) -> dict:
    from proprio_logs.api import diff_control_file

    t = time.perf_counter()
    res = diff_control_file(path, model=model, physical=physical, body=body)
    seconds = time.perf_counter() - t
    t0 = res.label.t0_ns
    truth = truth_events(path)
    tol = int(tolerance_s * 1e9)
    events = []
    for s, e, c, a in truth:
        match = [d for d in res.deviations if abs(d.start_ns - s) <= tol]
        events.append({
            "onset_s": (s - t0) / 1e9, "end_s": (e - t0) / 1e9, "commanded": c, "actual": a,
            "found": bool(match),
            "onset_error_s": min(((d.start_ns - s) / 1e9 for d in match), key=abs) if match else None,
            "kind": match[0].kind if match else None,
            "observed": match[0].observed if match else None,
        })
    false = [
        d for d in res.deviations
        if not any(d.start_ns < e and s < d.end_ns for s, e, _, _ in truth)
    ]
    return {
        "recording": str(path),
        "events": events,
        "deviations": [
            {"start_s": (d.start_ns - t0) / 1e9, "end_s": (d.end_ns - t0) / 1e9, "commanded": d.commanded,
             "observed": d.observed, "kind": d.kind, "sequence": list(d.observed_sequence)}
            for d in res.deviations
        ],
        "false_alarms": len(false),
        "physical_checked": res.physical is not None,
        "t0_ns": t0,
        "duration_s": (int(res.label.predictions.t_ns[-1]) - int(res.label.predictions.t_ns[0])) / 1e9,
        "model": str(res.label.model_path),
        "seconds": seconds,
    }


def injected(scenario: str, seed: int, floor: str, realism, r: dict) -> dict | None:
    """The injected drag or push of the plan, and the first reported deviation overlapping it
    (the ground truth's activity can change later than the force starts, or not at all when
    the body keeps its dominant direction while pushed sideways)."""
    from proprio_logs.sim.simulate import T0_NS, plan_scenario

    _, plan = plan_scenario("pepper", scenario, seed, floor=floor, realism=realism)
    if plan.drag is None:
        return None
    shift = (int(r["t0_ns"]) - (T0_NS + int(seed) % 100_000 * 3_600_000_000_000)) / 1e9
    a, b = plan.drag.t_s - shift, plan.drag.t_s + plan.drag.duration_s - shift
    hit = sorted((d for d in r["deviations"] if d["start_s"] < b and a < d["end_s"]), key=lambda d: d["start_s"])
    if plan.drag.along:
        direction = "backward" if plan.drag.velocity < 0 else "forward"
    else:
        direction = "left" if plan.drag.lateral > 0 else "right"
    return {"what": "push" if not plan.drag.along else "drag", "start_s": a, "end_s": b, "found": bool(hit),
            "delay_s": hit[0]["start_s"] - a if hit else None, "direction": direction,
            "kind": hit[0]["kind"] if hit else None, "observed": hit[0]["observed"] if hit else None}


def score_event(
    path: Path, scenario: str, floor: str, seed: int, realism, model: Path | None, tolerance_s: float, physical: bool = True,
    body: Path | None = None,
) -> dict:
    """`score_one` of an event recording, with its injected force (`injected`), the events during
    it dated by the force (`redate`) and a deviation over the force counted as no false alarm."""
    r = score_one(path, model, tolerance_s, physical, body)
    r["scenario"] = f"{scenario}/{floor}"
    r["injected"] = i = injected(scenario, seed, floor, realism, r)
    if i:  # a deviation over the injected force is no false alarm, whatever the truth's labels say
        redate(r, i, tolerance_s)
        r["false_alarms"] = sum(
            1 for d in r["deviations"]
            if not any(d["start_s"] < e["end_s"] and e["onset_s"] < d["end_s"] for e in r["events"])
            and not (d["start_s"] < i["end_s"] and i["start_s"] < d["end_s"])
        )
    return r


def redate(r: dict, inj: dict, tolerance_s: float) -> None:
    """Score the events during an injected force against the force's start (see the module text)."""
    for ev in r["events"]:
        if not inj["start_s"] - tolerance_s <= ev["onset_s"] < inj["end_s"]:
            continue
        match = [d for d in r["deviations"]
                 if abs(d["start_s"] - inj["start_s"]) <= tolerance_s and d["start_s"] < ev["end_s"] and ev["onset_s"] < d["end_s"]]
        ev["onset_s"] = inj["start_s"]
        ev["found"] = bool(match)
        ev["onset_error_s"] = min((d["start_s"] - inj["start_s"] for d in match), key=abs) if match else None
        ev["kind"] = match[0]["kind"] if match else None
        ev["observed"] = match[0]["observed"] if match else None
        ev["dated_by"] = "injected force"


TRUE_KIND = {"interference": "interference", "slick-interference": "interference", "push": "interference",
             "collision": "stalled", "skipped-command": "ignored-command"}
"""The deviation kind each scenario's event is (a drag or push is an external force)."""
ONSET_S = 0.3
"""The issue's onset bar: within 0.3 s of the force's start (or the body's change)."""


def scored_events(rs: list[dict], tolerance_s: float) -> list[dict]:
    """One row per event to find: the injected force of a drag or push (onset its start, the
    direction it pulls or pushes), else each truth event (a collision, a skipped command: the body
    stands, onset its change); ``found`` a deviation starting within ``tolerance_s`` of it."""
    out = []
    for r in rs:
        scenario = r["scenario"].split("/")[0]
        inj = r.get("injected")
        if inj:
            hit = [d for d in r["deviations"]
                   if abs(d["start_s"] - inj["start_s"]) <= tolerance_s and d["start_s"] < inj["end_s"]]
            d = min(hit, key=lambda d: abs(d["start_s"] - inj["start_s"])) if hit else None
            rows = [(inj["start_s"], inj["direction"], d)]
        else:
            rows = []
            for e in r["events"]:
                hit = [d for d in r["deviations"] if abs(d["start_s"] - e["onset_s"]) <= tolerance_s]
                d = min(hit, key=lambda d: abs(d["start_s"] - e["onset_s"])) if hit else None
                rows.append((e["onset_s"], "standing", d))
        for onset, direction, d in rows:
            out.append({
                "recording": r["recording"], "scenario": r["scenario"], "kind": TRUE_KIND[scenario],
                "direction": direction, "onset_s": onset, "found": d is not None,
                "reported_kind": d["kind"] if d else None, "reported_observed": d["observed"] if d else None,
                "onset_error_s": d["start_s"] - onset if d else None,
            })
    return out


def summary(scored: list[dict], results: dict, tolerance_s: float) -> list[str]:
    """Per true kind and scenario: found, right kind, right direction, onset within `ONSET_S`, the
    onset errors' range; then false alarms per hour over every recording scored."""
    lines = []
    groups = sorted({(e["kind"], e["scenario"]) for e in scored})
    for kind in sorted({k for k, _ in groups}) + ["all"]:
        for sc in sorted({s for k, s in groups if k == kind}) + ["all"]:
            es = [e for e in scored if (kind == "all" or e["kind"] == kind) and (sc == "all" or e["scenario"] == sc)]
            if not es or (kind == "all" and sc != "all"):
                continue
            f = [e for e in es if e["found"]]
            err = [e["onset_error_s"] for e in f]
            lines.append(
                f"{kind + ' ' + ('' if sc == 'all' else sc):40s} found {len(f)}/{len(es)}, right kind "
                f"{sum(e['reported_kind'] == e['kind'] for e in f)}, right direction "
                f"{sum(e['reported_observed'] == e['direction'] for e in f)}, onset within {ONSET_S} s "
                f"{sum(abs(x) <= ONSET_S for x in err)}" + (f" ({min(err):+.2f}..{max(err):+.2f} s)" if err else "")
            )
    rs = results["events"] + results["clean"]
    hours = sum(r.get("duration_s", 0.0) for r in rs) / 3600
    false = sum(r["false_alarms"] for r in results["events"]) + sum(len(r["deviations"]) for r in results["clean"])
    lines.append(f"false alarms: {false} in {hours:.2f} h ({false / hours if hours else float('nan'):.2f}/h); "
                 f"clean recordings with a deviation: {sum(1 for r in results['clean'] if r['deviations'])}/{len(results['clean'])}")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=None, help="model .onnx (default: the shipped pepper model)")
    ap.add_argument("--body", type=Path, default=None, help="body model .onnx for the physical check")
    ap.add_argument("--out", type=Path, default=Path("/tmp/score_diff_control"), help="folder for the simulated recordings")
    ap.add_argument("--json", type=Path, default=None, help="write every result as JSON")
    ap.add_argument("--tolerance", type=float, default=0.5, help="onset tolerance, seconds")
    ap.add_argument("--skip-samples", action="store_true", help="do not run on sample_logs/")
    ap.add_argument("--no-physical", action="store_true", help="the classifier alone (no physical cross-check)")
    ap.add_argument("--randomise", action="store_true", help="domain-randomised recordings (another unit each)")
    ap.add_argument("--only", default="", help="comma-separated scenarios of the event set to run (default: all)")
    ap.add_argument("--clean", type=int, default=len(CLEAN_SEEDS), help="how many clean script recordings")
    ap.add_argument("--more", type=int, default=0,
                    help="also N more seeds (7201, 7202, ...) of each scenario with an event")
    ap.add_argument("--more-from", type=int, default=7201, help="first seed of --more (10 per scenario)")
    ap.add_argument("--more-only", action="store_true", help="the --more seeds without the 16 standard recordings")
    ap.add_argument("--clean-from", type=int, default=None,
                    help="clean recordings from this seed on instead of 7101-7110")
    ap.add_argument("--dev", action="store_true",
                    help="the development seeds: --more-only --more 3 --more-from 9501 --clean 2 --clean-from 9601")
    ap.add_argument("--test", type=int, default=None, metavar="SEED",
                    help="a test range from SEED: --more-only --more 6 --more-from SEED --clean 8 --clean-from SEED+100")
    args = ap.parse_args(argv)
    if args.dev and args.test is not None:
        ap.error("--dev or --test, not both")
    if args.dev:
        args.more_only, args.more, args.more_from, args.clean, args.clean_from = True, 3, 9501, 2, 9601
    if args.test is not None:
        if 9501 <= args.test <= 9700 or 9301 <= args.test < 9500:
            ap.error("--test seeds must not be the development (9501-9700) or body-model (9301-9499) seeds")
        args.more_only, args.more, args.more_from, args.clean, args.clean_from = True, 6, args.test, 8, args.test + 100

    from proprio_logs.sim.params import Realism
    from proprio_logs.sim.simulate import simulate

    def realism(seed: int) -> Realism:
        return Realism(randomise=True, unit=seed % 7 + 1) if args.randomise else Realism()

    tag = "-rnd" if args.randomise else ""
    only = {s for s in args.only.split(",") if s}
    args.out.mkdir(parents=True, exist_ok=True)
    results: dict[str, list[dict]] = {"events": [], "clean": [], "samples": []}
    if not 0 <= args.more <= 10:
        ap.error("--more takes 0 to 10 (seeds from --more-from, 10 apart per scenario)")
    forces = [("interference", "grip"), ("interference", "slick"), ("slick-interference", "slick"), ("push", "grip"),
              ("collision", "grip"), ("skipped-command", "grip")]
    more = [(sc, fl, args.more_from + 10 * i + k) for i, (sc, fl) in enumerate(forces) for k in range(args.more)]
    for scenario, floor, seed in ([] if args.more_only else EVENT_SETS) + more:
        if only and scenario not in only:
            continue
        p = args.out / f"{scenario}-{floor}-{seed}{tag}.mcap"
        if not p.exists():
            simulate("pepper", scenario, seed, p, floor=floor, realism=realism(seed))
        r = score_event(p, scenario, floor, seed, realism(seed), args.model, args.tolerance, not args.no_physical, args.body)
        results["events"].append(r)
        for ev in r["events"]:
            how = "MISSED" if not ev["found"] else f"found ({ev['onset_error_s']:+.2f} s, {ev['kind']})"
            print(f"{p.name:34s} event {ev['commanded']:>10s}->{ev['actual']:<10s} at {ev['onset_s']:7.2f} s: {how}")
        print(f"{p.name:34s} false alarms: {r['false_alarms']}")
        if r["injected"]:
            i = r["injected"]
            print(f"{p.name:34s} injected {i['what']} at {i['start_s']:.2f} s: "
                  + (f"reported {i['delay_s']:+.2f} s after it starts" if i["found"] else "NOT REPORTED"))
    clean = CLEAN_SEEDS if args.clean_from is None else list(range(args.clean_from, args.clean_from + args.clean))
    for seed in clean[: args.clean]:
        p = args.out / f"script-{seed}{tag}.mcap"
        if not p.exists():
            simulate("pepper", "script", seed, p, realism=realism(seed))
        r = score_one(p, args.model, args.tolerance, not args.no_physical, args.body)
        results["clean"].append(r)
        print(f"{p.name:34s} clean: {len(r['deviations'])} deviation(s) {r['deviations'] if r['deviations'] else ''}")
    if not args.skip_samples:
        for p in sorted((ROOT / "sample_logs").glob("*.mcap")):
            try:
                r = score_one(p, None, args.tolerance, not args.no_physical)
            except Exception as e:  # a sample of another robot without a shipped model, say
                print(f"sample {p.name}: {type(e).__name__}: {e}")
                continue
            results["samples"].append(r)
            devs = ", ".join(f"{d['kind']} {d['commanded']}->{d['observed']} at {d['start_s']:.1f}-{d['end_s']:.1f} s" for d in r["deviations"])
            found = sum(e["found"] for e in r["events"])
            print(f"sample {p.name}: {len(r['deviations'])} deviation(s) [{devs}]; truth events found {found}/{len(r['events'])}")

    scored = scored_events(results["events"], args.tolerance)
    print()
    print(f"{'development' if args.dev else 'test' if args.test is not None else 'chosen'} seeds, "
          f"{'randomised bodies' if args.randomise else 'today’s body'}:")
    for line in summary(scored, results, args.tolerance):
        print("  " + line)
    ev = [e for r in results["events"] for e in r["events"]]
    found = sum(e["found"] for e in ev)
    clean_devs = sum(len(r["deviations"]) for r in results["clean"])
    results["scored"] = scored
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0 if found == len(ev) and clean_devs == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

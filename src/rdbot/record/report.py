"""A scenario's report: one self-contained HTML page (pictures embedded) built from its recording.

    write_report(Path("report"), site, read(Path("run.mcap")), summary)   # report/index.html

The page shows the floor plan with the true and estimated paths, people, near-misses and
collisions; each delivery's timeline; localisation error, speed, battery and clearance over
time; and the scenario's JSON summary. It needs no network and no other file. A suite's index
(`write_index`) links its runs' pages.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path
from typing import Any

from rdbot.record import plots
from rdbot.record import topics as t
from rdbot.record.reader import Recording
from rdbot.record.replay import offset_ns
from rdbot.sites import Site

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 1.5em auto; max-width: 1180px; color: #222; }
h1 { font-size: 1.5em; margin-bottom: .2em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
.verdict { font-size: 1.1em; padding: .5em .8em; border-radius: 6px; display: inline-block; }
.ok { background: #e3f6e3; } .bad { background: #fde2e2; }
.cols { display: flex; gap: 1.5em; align-items: flex-start; flex-wrap: wrap; }
table { border-collapse: collapse; } td, th { padding: .25em .6em; border-bottom: 1px solid #ddd;
text-align: left; vertical-align: top; } pre { background: #f6f6f6; padding: 1em; overflow: auto; }
img { max-width: 100%; border: 1px solid #eee; }
"""


def series(recording: Recording) -> plots.Series:
    """The run sampled at each picture: the brain's status paired with the world's truth."""
    zero = offset_ns(recording)
    truth = dict(recording.json(t.SIM_STATUS))
    s = plots.Series()
    for log_time, status in recording.json(t.STATUS):
        world = truth.get(log_time)
        if world is None:
            continue
        s.t.append((log_time - zero) / 1e9)
        s.est.append((status["x"], status["y"]))
        s.true.append((world["x"], world["y"]))
        s.state.append(status["state"])
        s.order.append(status.get("order_id"))
        s.speed.append(world["speed_mps"])
        s.battery.append(world["battery_pct"])
        s.clearance.append(math.nan if world["min_clearance_m"] is None else world["min_clearance_m"])
        s.nearest_person.append(math.nan if world["nearest_person_m"] is None else world["nearest_person_m"])
        s.people.append(world.get("people", []))
    return s


def _stretches(s: plots.Series, order_id: str) -> list[tuple[str, float, float]]:
    """(state, from, to) of the time `order_id` was the brain's current order."""
    out: list[tuple[str, float, float]] = []
    for now, state, order in zip(s.t, s.state, s.order, strict=True):
        if order != order_id:
            continue
        if out and out[-1][0] == state:
            out[-1] = (state, out[-1][1], now)
        else:
            out.append((state, now, now))
    return out


def _img(png: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def _deliveries(s: plots.Series, summary: dict[str, Any]) -> str:
    rows = []
    for d in summary["deliveries"]:
        legs = ", ".join(f"{state.replace('_', ' ').lower()} {a:.0f}-{b:.0f} s" for state, a, b in
                         _stretches(s, d["id"]))
        took = "" if d["duration_s"] is None else f"{d['duration_s']:.0f} s"
        why = "" if d["status"] == "delivered" else str(d["reason"] or "")
        cells = (d["id"], str(d["room"]), f"{d['status']} {why}", took, legs)
        rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    head = "<tr><th>order</th><th>room</th><th>outcome</th><th>order to close</th><th>timeline</th></tr>"
    return f"<table>{head}{''.join(rows)}</table>"


def page(site: Site, recording: Recording, summary: dict[str, Any]) -> str:
    """The report's HTML text."""
    s = series(recording)
    good = summary["failed"] == 0 and summary["unfinished"] == 0 and summary["collisions"] == 0
    verdict = (f"{summary['delivered']} delivered, {summary['failed']} failed, {summary['unfinished']} "
               f"unfinished; {summary['collisions']} collisions, {len(s.near_misses())} near-misses; "
               f"localisation error mean {summary['loc_error_mean_m']:.2f} m, "
               f"max {summary['loc_error_max_m']:.2f} m")
    damage = f"<p class='verdict bad'>{html.escape(recording.damage)}</p>" if recording.damage else ""
    trolleys = json.loads(recording.metadata.get(t.SIM_METADATA, {}).get("trolleys", "[]"))
    plan = _img(plots.floor_plan(site, s, summary["collision_log"], trolleys), "floor plan with the paths")
    title = f"R.D scenario on {html.escape(site.name)}, seed {summary['seed']}"
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>{_STYLE}</style></head><body>
<h1>{title}</h1>
<p class="verdict {'ok' if good else 'bad'}">{html.escape(verdict)}</p>{damage}
<div class="cols"><div>{plan}</div><div style="flex: 1; min-width: 480px">
<h2>Deliveries</h2>{_deliveries(s, summary)}
<h2>Mission</h2>{_img(plots.timeline(s), "mission state over time")}
<h2>Over time</h2>{_img(plots.over_time(s), "localisation error, speed, battery and clearance")}
</div></div>
<h2>Summary</h2><pre>{html.escape(json.dumps(summary, indent=2))}</pre>
<p>Drawn from the recording {html.escape(recording.path.name)}: Foxglove opens it with
docs/foxglove-layout.json, and <code>rdbot replay</code> replays it.</p>
</body></html>
"""


def write_report(folder: Path, site: Site, recording: Recording, summary: dict[str, Any]) -> Path:
    """Write folder/index.html and folder/summary.json; the page's path."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    index = folder / "index.html"
    index.write_text(page(site, recording, summary))
    return index


def index_page(merged: dict[str, Any]) -> str:
    """The HTML text of a suite's index: one row per run, linking its page, then the merged JSON."""
    rows = []
    for run in merged["runs"]:
        s = run["summary"]
        name = html.escape(run["name"])
        link = f'<a href="{html.escape(run["report"])}">{name}</a>' if run.get("report") else name
        verdict = "passed" if run["passed"] else "failed: " + "; ".join(run["failures"])
        cells = ("-", "-", "-", "-") if s is None else (
            f"{s['delivered']} delivered, {s['failed']} failed, {s['unfinished']} unfinished",
            str(s["collisions"]), f"{s['loc_error_mean_m']:.2f} / {s['loc_error_max_m']:.2f} m",
            f"{s['sim_s']:.0f} s")
        row = f"<td>{link}</td>" + "".join(f"<td>{html.escape(c)}</td>" for c in (verdict, *cells))
        rows.append(f"<tr class=\"{'ok' if run['passed'] else 'bad'}\">{row}</tr>")
    good = merged["failed"] == 0
    title = f"R.D scenario suite {html.escape(merged['suite'])}"
    verdict = (f"{merged['passed']} passed, {merged['failed']} failed; {merged['sim_s'] / 3600:.2f} "
               f"simulated hours in {merged['wall_s']:.0f} s with {merged['jobs']} job(s)")
    head = ("<tr><th>run</th><th>checks</th><th>deliveries</th><th>collisions</th>"
            "<th>localisation error mean / max</th><th>simulated</th></tr>")
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>{_STYLE}</style></head><body>
<h1>{title}</h1>
<p class="verdict {'ok' if good else 'bad'}">{html.escape(verdict)}</p>
<table>{head}{''.join(rows)}</table>
<h2>Merged result</h2><pre>{html.escape(json.dumps(merged, indent=2))}</pre>
</body></html>
"""


def write_index(folder: Path, merged: dict[str, Any]) -> Path:
    """Write a suite's folder/index.html and folder/summary.json (the runs' pages are beside); the page."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(merged, indent=2) + "\n")
    index = folder / "index.html"
    index.write_text(index_page(merged))
    return index

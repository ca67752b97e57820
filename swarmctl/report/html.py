"""`swarmctl report`: one self-contained index.html (opens offline: the figures are PNG data
URIs, the map is an SVG drawn by a few lines of inline JavaScript, nothing is fetched), the
same figures as PNG files beside it, and map.geojson when the log has an origin.

The page: the summary table; the map with its grid, obstacles, base and targets, coloured by
the visits counted up to the round a slider picks, with that round's chain and UAVs; chain cost
and worst link per round; coverage against the lower bound; every UAV's role per round and its
events; idleness (the summary's steady-state figures, the stalest target over mission time and
every target's worst wait on the map: report/idleness.py); battery curves (flights); the
flight's events.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

from ..runlog.reader import Run
from . import figures, idleness
from .chain_hold import chain_hold

__all__ = ["write_report", "page", "STYLE", "png_tag", "MAP_SCRIPT", "map_data"]

STYLE = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;color:#222;background:#fafafa}
header{background:#23395d;color:#fff;padding:14px 24px}header h1{margin:0;font-size:20px}
header p{margin:4px 0 0;font-size:13px;opacity:.85}
main{padding:12px 24px;max-width:1200px}section{background:#fff;border:1px solid #ddd;border-radius:6px;
margin:12px 0;padding:10px 16px}h2{font-size:15px;margin:4px 0 10px}
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
.row{display:flex;flex-wrap:wrap;gap:16px;align-items:flex-start}img{max-width:100%;height:auto}
#mapbox svg{background:#fff;border:1px solid #ccc}#controls{display:flex;gap:10px;align-items:center;margin:6px 0}
#round{width:420px}#info{font-size:13px;line-height:1.5;min-width:260px}.muted{color:#777;font-size:12px}
"""

# Draws the map for the round the slider picks: counts are summed from the rounds' visits, so
# the page carries each round once, not a table of counts per round.
# The map's drawing, shared by the report's page and the live console (console/): area,
# obstacles, a cell per node (coloured by `paint`), the base, the targets, a chain polyline and a
# layer for the UAVs; data as `map_data` shapes it.
MAP_SCRIPT = r"""
'use strict';
function swarmMap(svg, D, W) {
  const NS = 'http://www.w3.org/2000/svg';
  const PAD = 16;
  const xs = D.nodes.map(n => n[0]).concat(D.area.map(p => p[0]));
  const ys = D.nodes.map(n => n[1]).concat(D.area.map(p => p[1]));
  const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  const k = (W - 2 * PAD) / Math.max(x1 - x0, y1 - y0, 1e-9);
  const H = Math.round((y1 - y0) * k + 2 * PAD);
  svg.setAttribute('viewBox', '0 0 ' + W + ' ' + H);
  svg.setAttribute('width', W); svg.setAttribute('height', H);
  const X = x => PAD + (x - x0) * k, Y = y => H - PAD - (y - y0) * k;
  const unX = px => x0 + (px - PAD) / k, unY = py => y0 + (H - PAD - py) / k;
  function el(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const a in attrs) e.setAttribute(a, attrs[a]);
    (parent || svg).appendChild(e);
    return e;
  }
  const pts = p => p.map(q => X(q[0]).toFixed(1) + ',' + Y(q[1]).toFixed(1)).join(' ');
  el('polygon', {points: pts(D.area), fill: 'none', stroke: '#444', 'stroke-dasharray': '5,3'});
  D.boxes.forEach(b => el('rect', {x: X(b[0]), y: Y(b[1] + b[3]), width: b[2] * k, height: b[3] * k,
                                   fill: '#8b5a2b', opacity: 0.85}));
  D.polygons.forEach(p => el('polygon', {points: pts(p), fill: '#8b5a2b', opacity: 0.85}));
  const VIR = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function colour(t) {
    const s = Math.min(Math.max(t, 0), 1) * (VIR.length - 1), i = Math.min(Math.floor(s), VIR.length - 2), f = s - i;
    const c = VIR[i].map((v, j) => Math.round(v + f * (VIR[i + 1][j] - v)));
    return 'rgb(' + c.join(',') + ')';
  }
  const side = Math.max(2, D.spacing * k * 0.8);
  const cells = D.nodes.map((n, i) => el('rect', {x: X(n[0]) - side / 2, y: Y(n[1]) - side / 2, width: side,
                                                  height: side, rx: 1, 'data-node': i}));
  const labels = D.nodes.length <= 400 ? D.nodes.map(n => el('text', {x: X(n[0]), y: Y(n[1]) + 3,
      'font-size': Math.min(10, side * 0.6), 'text-anchor': 'middle', fill: '#fff', 'pointer-events': 'none'})) : [];
  const chain = el('polyline', {fill: 'none', stroke: '#e41a1c', 'stroke-width': 3, 'stroke-linejoin': 'round',
                                'pointer-events': 'none'});
  const uavLayer = el('g', {'pointer-events': 'none'});
  const b = D.nodes[D.base];
  el('text', {x: X(b[0]), y: Y(b[1]) + 7, 'font-size': 22, 'text-anchor': 'middle', fill: '#e41a1c',
              'pointer-events': 'none'}).textContent = '\u2605';
  D.targets.forEach(t => el('circle', {cx: X(D.nodes[t][0]), cy: Y(D.nodes[t][1]), r: side * 0.7, fill: 'none',
                                        stroke: '#ff00ff', 'stroke-width': 2.5, 'pointer-events': 'none'}));
  function paint(counts) {
    const top = Math.max(1, ...counts);
    cells.forEach((e, i) => e.setAttribute('fill', colour(counts[i] / top)));
    labels.forEach((e, i) => { e.textContent = counts[i]; });
  }
  function drawChain(nodes) {
    chain.setAttribute('points', nodes.map(n => X(D.nodes[n][0]) + ',' + Y(D.nodes[n][1])).join(' '));
  }
  return {svg, el, X, Y, unX, unY, cells, chain, uavLayer, paint, drawChain};
}
"""

# Draws the map for the round the slider picks: counts are summed from the rounds' visits, so
# the page carries each round once, not a table of counts per round.
SCRIPT = r"""
'use strict';
(function () {
  const D = JSON.parse(document.getElementById('run-data').textContent);
  const slider = document.getElementById('round');
  const info = document.getElementById('info');
  const M = swarmMap(document.getElementById('map'), D, 560);
  const el = M.el, X = M.X, Y = M.Y, uavLayer = M.uavLayer;
  const counts = new Array(D.nodes.length).fill(0);
  let upto = -1;
  function countsAt(r) {
    if (r < upto) { counts.fill(0); upto = -1; }
    for (let i = upto + 1; i <= r; i++) D.rounds[i].visits.forEach(v => { counts[v] += 1; });
    upto = r;
    return counts;
  }
  function show(r) {
    if (!D.rounds.length) { info.textContent = 'no rounds in this log'; return; }
    const R = D.rounds[r];
    M.paint(countsAt(r));
    M.drawChain(R.chain);
    while (uavLayer.firstChild) uavLayer.removeChild(uavLayer.firstChild);
    Object.keys(R.assignment).forEach(u => {
      const n = D.nodes[R.assignment[u]], m = u === R.master;
      el('circle', {cx: X(n[0]), cy: Y(n[1]), r: m ? 7 : 5, fill: m ? '#e41a1c' : '#fff', stroke: '#000'}, uavLayer);
      el('text', {x: X(n[0]) + 8, y: Y(n[1]) - 6, 'font-size': 11, fill: '#000'}, uavLayer).textContent = u;
    });
    const rows = [['round', R.round + ' of ' + (D.rounds.length - 1)], ['master', R.master || '-'],
      ['chain', R.chain.join(' \u2192 ')], ['chain cost', R.comm_cost], ['worst link', R.bottleneck_cost]];
    if (R.t_s !== null && R.t_s !== undefined) rows.push(['mission time', R.t_s + ' s']);
    rows.push(['events', R.events.length ? R.events.join(', ') : '-']);
    info.replaceChildren(...rows.map(([a, v]) => {
      const p = document.createElement('div'); const s = document.createElement('b');
      s.textContent = a + ': '; p.appendChild(s); p.appendChild(document.createTextNode(String(v))); return p;
    }));
  }
  slider.max = Math.max(0, D.rounds.length - 1);
  slider.value = slider.max;
  slider.addEventListener('input', () => show(Number(slider.value)));
  let timer = null;
  document.getElementById('play').addEventListener('click', ev => {
    if (timer) { clearInterval(timer); timer = null; ev.target.textContent = 'play'; return; }
    if (Number(slider.value) >= Number(slider.max)) slider.value = 0;
    ev.target.textContent = 'pause';
    timer = setInterval(() => {
      if (Number(slider.value) >= Number(slider.max)) { clearInterval(timer); timer = null;
        ev.target.textContent = 'play'; return; }
      slider.value = Number(slider.value) + 1; show(Number(slider.value));
    }, 150);
  });
  show(Number(slider.value));
})();
"""


def png_tag(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _table(rows: list[tuple[str, Any]]) -> str:
    body = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_fmt(v))}</td></tr>" for k, v in rows)
    return f"<table>{body}</table>"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(map(str, v)) or "-"
    return "-" if v is None else str(v)


def page(title: str, subtitle: str, sections: list[tuple[str, str]], script: str = "") -> str:
    body = "".join(f"<section><h2>{html.escape(h)}</h2>{content}</section>" for h, content in sections)
    return (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><style>{STYLE}</style></head>"
            f"<body><header><h1>{html.escape(title)}</h1><p>{html.escape(subtitle)}</p></header><main>{body}</main>"
            f"{script}</body></html>\n")


def map_data(xy_m: Any, base: int, *, area: list[list[float]], boxes: list[list[float]],
             polygons: list[list[list[float]]], targets: list[int], spacing_m: float) -> dict[str, Any]:
    """The map as MAP_SCRIPT draws it (a run log's, or a flying swarm's)."""
    return {"nodes": [[round(float(x), 3), round(float(y), 3)] for x, y in xy_m], "base": int(base),
            "area": area, "boxes": boxes, "polygons": polygons, "targets": list(targets), "spacing": spacing_m}


def _data(run: Run) -> dict[str, Any]:
    def kinds(r: dict[str, Any]) -> list[str]:
        return [f"{e.get('kind')}" + (f" {e['uav']}" if e.get("uav") else "") for e in r.get("events", [])]

    return {
        **map_data(run.xy_m, run.base, area=run.area, boxes=run.boxes, polygons=run.polygons,
                   targets=run.targets, spacing_m=run.spacing_m),
        "rounds": [{"round": r.get("round", i), "master": r.get("master"), "chain": r.get("chain", []),
                    "assignment": r.get("assignment", {}), "visits": r.get("visits", []),
                    "comm_cost": r.get("comm_cost"), "bottleneck_cost": r.get("bottleneck_cost"),
                    "t_s": r.get("t_s"), "events": kinds(r)} for i, r in enumerate(run.rounds)],
    }


def _summary_rows(run: Run) -> list[tuple[str, Any]]:
    h, s = run.header, run.summary or {}
    rows: list[tuple[str, Any]] = [("mission", run.name), ("mode", run.mode), ("policy", h.get("policy")),
                                   ("solver", h.get("solver")), ("beta", h.get("beta")), ("UAVs", run.uavs),
                                   ("nodes", len(h["nodes"])), ("links", len(h["edges"])),
                                   ("obstacles", len(run.boxes) + len(run.polygons))]
    for key in ("reason", "rounds", "covered", "max_visits", "avg_visits", "comm_cost_mean", "comm_cost_max",
                "bottleneck_max", "lower_bound", "t_s", "mission_s", "flight_distance_m", "detour_m", "landed",
                "not_landed", "lost", "records_lost", "uav_waits", "empty_sky_s"):
        if key in s:
            rows.append((key, s[key]))
    hold = chain_hold(run)
    if hold is not None and hold.looks:
        rows.append(("chain joined in rounds (3D)", f"{100 * hold.fraction_3d:.1f} % of {hold.looks} samples "
                                                    f"(on the map plane {100 * hold.fraction_plane:.1f} %)"))
    if not s:
        rows.append(("summary", "none: the log ends before the run did"))
    return rows


def _events_table(run: Run, limit: int = 300) -> str:
    if not run.events:
        return "<p class=\"muted\">No flight events in this log.</p>"
    rows = []
    for e in run.events[:limit]:
        rest = {k: v for k, v in e.items() if k not in ("type", "t_s", "kind")}
        rows.append(f"<tr><td>{e.get('t_s')}</td><td>{html.escape(str(e.get('kind')))}</td>"
                    f"<td style=\"text-align:left\">{html.escape(json.dumps(rest)[:200])}</td></tr>")
    more = f"<p class=\"muted\">{len(run.events) - limit} more in the log.</p>" if len(run.events) > limit else ""
    return f"<table><tr><th>t_s</th><th>kind</th><th>fields</th></tr>{''.join(rows)}</table>{more}"


def write_report(run: Run, out_dir: str | Path) -> Path:
    """Write index.html, the PNGs and (with an origin) map.geojson into `out_dir`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pngs = {"map": figures.map_figure(run, out / "map.png"), "cost": figures.cost_figure(run, out / "chain-cost.png"),
            "coverage": figures.coverage_figure(run, out / "coverage.png"),
            "timeline": figures.timeline_figure(run, out / "timeline.png")}
    battery = figures.battery_figure(run, out / "battery.png")
    if run.frame is not None:
        from ..exchange.geojson import run_geojson

        (out / "map.geojson").write_text(json.dumps(run_geojson(run)), encoding="utf-8")
    data = json.dumps(_data(run), separators=(",", ":")).replace("</", "<\\/")
    interactive = (
        "<div class=\"row\"><div id=\"mapbox\"><div id=\"controls\"><button id=\"play\">play</button>"
        "<input type=\"range\" id=\"round\" min=\"0\" value=\"0\" step=\"1\" aria-label=\"round\"></div>"
        "<svg id=\"map\" xmlns=\"http://www.w3.org/2000/svg\"></svg></div><div id=\"info\"></div></div>"
        "<p class=\"muted\">Cells: visits counted up to the chosen round. Red line: that round's chain from the "
        "base (\u2605). Circles: the UAVs at their nodes (red: the master). Magenta rings: targets.</p>")
    sections = [
        ("Summary", _table(_summary_rows(run))),
        ("Map and the chain of any round", interactive),
        ("Final visits", png_tag(pngs["map"], "map with visit heatmap")),
        ("Chain cost and worst link per round", png_tag(pngs["cost"], "chain cost per round")),
        ("Coverage against the lower bound", png_tag(pngs["coverage"], "coverage over rounds")),
        ("Roles and events per UAV", png_tag(pngs["timeline"], "timeline")),
    ]
    idle = idleness.node_idleness(run)
    if idle is not None:
        series = idleness.series_figure(run, idle, out / "idleness.png")
        stale = idleness.map_figure(run, idle, out / "idleness-map.png")
        sections.append(("Idleness", _table(idleness.rows(run, idle))
                         + png_tag(series, "worst idleness over time") + png_tag(stale, "worst idleness per target")))
    if battery is not None:
        sections.append(("Battery", png_tag(battery, "battery per UAV")))
    if run.mode == "flight" or run.events:  # a simulation logs its waits for a UAV as events
        sections.append(("Flight events" if run.mode == "flight" else "Events", _events_table(run)))
    subtitle = f"{run.mode} log {run.path.name}: {len(run.rounds)} rounds, {len(run.uavs)} UAVs"
    script = (f"<script id=\"run-data\" type=\"application/json\">{data}</script>"
              f"<script>{MAP_SCRIPT}{SCRIPT}</script>")
    index = out / "index.html"
    index.write_text(page(f"swarmctl report: {run.name}", subtitle, sections, script), encoding="utf-8")
    return index

"""An offline browser replay of a run: one self-contained HTML file.

The page has no external resource (no CDN, no server, no font download): the script
and the style are inline and the run is embedded as compact JSON — node coordinates in
decimetres from the network's corner, times in deciseconds, battery in tenths of a
percent, information gain in hundredths of a unit, trajectories stored per drone with
start times as gaps after the previous arc's end. The paper's 30-drone, 150-parcel run
with four strategies makes a 0.68 MB page (``bench/results/viz.md``).

The page draws on a ``<canvas>``: roads (optionally coloured by age of information),
communication disks, merging clusters ringed and linked for 20 s, drones coloured by
leg, open parcel origins and destinations, stations, a clock and the running
information gain. Controls: timeline slider, play/pause, speed, strategy, toggles for
disks, segment ages and parcels; hovering a drone shows its state, battery and parcel.

Test hooks: ``window.fleetwatchReplay`` has ``setTime(t)``, ``getTime()``,
``getDronePositions()`` (``[{drone, x, y, state, battery, parcel}]`` in network
metres), ``getInfoGain()``, ``strategies()``, ``setStrategy(name)``, ``play()``,
``pause()``, ``isPlaying()``, ``setSpeed(x)``, ``setToggle(name, on)``,
``hover(drone)`` (returns the tooltip text), ``screenPosition(drone)`` (CSS pixels in
the canvas) and ``horizon()``. Positions follow the
rules of :meth:`fleetwatch.viz.states.DroneTracks.state_at`.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch import __version__
from fleetwatch.runfolder.read import RunFolder, StrategyRun
from fleetwatch.runfolder.schema import LEGS
from fleetwatch.viz.palette import (
    DESTINATION,
    HIGHLIGHT,
    LEG_COLORS,
    NETWORK,
    OKABE_ITO,
    ORIGIN,
    STATION,
    strategy_color,
)

__all__ = ["replay_data", "replay_html", "write_replay"]

_Q_XY = 0.1  # metres per coordinate unit
_Q_T = 0.1  # seconds per time unit
_Q_BAT = 0.1  # percent per battery unit
_Q_GAIN = 0.01  # information units per gain unit


def _ints(a: Any, q: float) -> list[int]:
    return [int(v) for v in np.rint(np.asarray(a, dtype=np.float64) / q)]


def _times(a: Any) -> list[int]:
    """Quantised times; a missing time (NaN) becomes -1."""
    x = np.asarray(a, dtype=np.float64)
    return [int(v) if np.isfinite(v) else -1 for v in np.rint(x / _Q_T)]


def _strategy_data(run: RunFolder, sr: StrategyRun, k: int) -> dict[str, Any]:
    tr = sr.trajectory  # sorted by drone, then start time (load_run)
    ids = sr.drone_ids
    ts = np.rint(tr["t_start_s"] / _Q_T).astype(np.int64)
    te = np.rint(tr["t_end_s"] / _Q_T).astype(np.int64)
    gap = ts.copy()  # start as a gap after the previous arc of the same drone
    same = np.zeros(len(tr), dtype=bool)
    same[1:] = tr["drone"][1:] == tr["drone"][:-1]
    gap[1:][same[1:]] = ts[1:][same[1:]] - te[:-1][same[1:]]
    counts = [int((tr["drone"] == d).sum()) for d in ids]
    leg_code = {leg: i for i, leg in enumerate(LEGS)}
    start = {
        int(d): (int(n), float(b))
        for d, n, b in zip(
            sr.drones["drone"], sr.drones["start_node"], sr.drones["start_battery_pct"], strict=True
        )
    }
    first_rows = np.cumsum([0, *counts])[:-1]
    node0, bat0 = [], []
    for d, r0, c in zip(ids, first_rows, counts, strict=True):
        n0, b0 = start.get(int(d), (int(tr["from_node"][r0]) if c else 0, 100.0))
        node0.append(n0)
        bat0.append(round(b0 / _Q_BAT))
    ev = sr.events
    charge = []
    for d in ids:
        mine = ev["drone"] == d
        cs = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_start")])
        ce = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_end")])
        charge.append([_times(cs), _times(ce)])
    m = sr.cluster_events()
    clusters = sorted(set(ev["cluster"][m].tolist()))
    cidx = {c: i for i, c in enumerate(clusters)}
    # One merge per (time, cluster): the events log one row per member.
    merges = sorted(
        {(int(t), cidx[c]) for t, c in zip(_times(ev["time_s"][m]), ev["cluster"][m], strict=True)}
    )
    pr = sr.parcels
    metrics = {k2: v for k2, v in sr.all_metrics.items() if isinstance(v, int | float | str | bool)}
    return {
        "name": sr.name,
        "color": strategy_color(sr.name, k),
        "horizon": int(np.ceil(sr.horizon_s / _Q_T)),
        "drones": [int(d) for d in ids],
        "count": counts,
        "node0": node0,
        "bat0": bat0,
        "gap": [int(v) for v in gap],
        "dur": [int(v) for v in te - ts],
        "a": [int(v) for v in tr["from_node"]],
        "b": [int(v) for v in tr["to_node"]],
        "leg": "".join(str(leg_code.get(str(v), 0)) for v in tr["leg"]),
        "bat": _ints(tr["battery_pct"], _Q_BAT),
        "p": [int(v) for v in tr["parcel"]],
        "g": _ints(tr["info_gain"], _Q_GAIN),
        "seg": [int(v) for v in tr["segment"]],
        "charge": charge,
        "clusters": [[int(x) for x in c.split(";") if x.strip().lstrip("-").isdigit()] for c in clusters],
        "merges": [list(x) for x in merges],
        "parcels": {
            "o": [int(v) for v in pr["origin"]],
            "d": [int(v) for v in pr["destination"]],
            "rel": _times(pr["release_s"]),
            "pick": _times(pr["pickup_s"]),
            "del": _times(pr["delivered_s"]),
        },
        "metrics": metrics,
    }


def replay_data(run: RunFolder, strategies: list[str] | None = None) -> dict[str, Any]:
    """Return the compact, JSON-ready data that the replay page embeds.

    Parameters
    ----------
    run
        The run folder.
    strategies
        Strategies to include (default: all).

    Returns
    -------
    dict
        Network (quantised), parameters the page needs and one entry per strategy.
    """
    net = run.network
    o = net.xy.min(axis=0)
    rel = np.rint((net.xy - o) / _Q_XY).astype(np.int64)
    names = strategies if strategies is not None else run.strategies
    return {
        "version": 1,
        "fleetwatch": __version__,
        "name": net.name,
        "run": run.path.name,
        "origin": [float(o[0]), float(o[1])],
        "q": {"xy": _Q_XY, "t": _Q_T, "bat": _Q_BAT, "gain": _Q_GAIN},
        "nodes": [int(v) for v in rel.ravel()],
        "segs": [int(v) for v in np.stack([net.seg_u, net.seg_v], axis=1).ravel()],
        "commRange": run.comm_range_m,
        "fade": float(run.params.information.saturation_s),
        "cons": float(run.params.fleet.consumption_pct_per_min),
        "stations": [int(s) for s in run.stations],
        "strategies": [_strategy_data(run, run.strategy(n), k) for k, n in enumerate(names)],
    }


def replay_html(run: RunFolder, strategies: list[str] | None = None) -> str:
    """Return the replay page of a run as one self-contained HTML string."""
    data = json.dumps(replay_data(run, strategies), separators=(",", ":"), ensure_ascii=False)
    data = data.replace("</", "<\\/")  # never close the script element early
    colors = {
        "legs": LEG_COLORS,
        "network": NETWORK,
        "highlight": HIGHLIGHT,
        "origin": ORIGIN,
        "destination": DESTINATION,
        "station": STATION,
        "fresh": OKABE_ITO["blue"],
    }
    title = html.escape(f"fleetwatch replay — {run.path.name}")
    return (
        _TEMPLATE.replace("__TITLE__", title)
        .replace("__COLORS__", json.dumps(colors))
        .replace("__DATA__", data)
    )


def write_replay(run: RunFolder, out: str | Path, strategies: list[str] | None = None) -> Path:
    """Write the replay page to ``out`` and return its path."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(replay_html(run, strategies), encoding="utf-8")
    return path


_TEMPLATE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>__TITLE__</title>
<style>
  html, body { margin: 0; height: 100%; font: 13px/1.35 system-ui, sans-serif; color: #222; }
  body { display: flex; flex-direction: column; }
  #bar { display: flex; flex-wrap: wrap; gap: 10px; align-items: center; padding: 6px 10px;
         background: #f4f4f4; border-bottom: 1px solid #ccc; }
  #bar label { white-space: nowrap; }
  #slider { flex: 1 1 300px; }
  #clock { font-family: ui-monospace, monospace; min-width: 15em; }
  #wrap { position: relative; flex: 1 1 auto; min-height: 300px; }
  #map { position: absolute; inset: 0; width: 100%; height: 100%; display: block; }
  #tip { position: absolute; pointer-events: none; background: rgba(255,255,255,0.95);
         border: 1px solid #888; padding: 4px 6px; border-radius: 3px; display: none;
         font-size: 12px; white-space: pre; }
  #legend { position: absolute; right: 8px; bottom: 8px; background: rgba(255,255,255,0.85);
            padding: 4px 8px; border: 1px solid #ccc; font-size: 12px; }
  #legend span { display: inline-block; width: 10px; height: 10px; border-radius: 5px;
                 margin: 0 4px 0 10px; vertical-align: -1px; border: 1px solid #000; }
</style>
</head>
<body>
<div id="bar">
  <button id="play" type="button">&#9654; play</button>
  <label>speed <select id="speed">
    <option value="1">1&times;</option><option value="10">10&times;</option>
    <option value="30" selected>30&times;</option><option value="60">60&times;</option>
    <option value="120">120&times;</option><option value="300">300&times;</option>
  </select></label>
  <input id="slider" type="range" min="0" max="1" step="0.1" value="0" aria-label="time">
  <span id="clock"></span>
  <label>strategy <select id="strategy"></select></label>
  <label><input id="tog-disks" type="checkbox" checked> comm disks</label>
  <label><input id="tog-ages" type="checkbox" checked> segment ages</label>
  <label><input id="tog-parcels" type="checkbox" checked> parcels</label>
</div>
<div id="wrap"><canvas id="map"></canvas><div id="tip"></div><div id="legend"></div></div>
<script id="fleetwatch-data" type="application/json">__DATA__</script>
<script>
"use strict";
(function () {
  const C = __COLORS__;
  const D = JSON.parse(document.getElementById("fleetwatch-data").textContent);
  const LEGS = ["pickup", "deliver", "charge"];
  const qxy = D.q.xy, qt = D.q.t, qb = D.q.bat, qg = D.q.gain;
  const nNodes = D.nodes.length / 2, nSegs = D.segs.length / 2;
  const NX = new Float64Array(nNodes), NY = new Float64Array(nNodes);
  for (let i = 0; i < nNodes; i++) { NX[i] = D.nodes[2 * i] * qxy; NY[i] = D.nodes[2 * i + 1] * qxy; }
  let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
  for (let i = 0; i < nNodes; i++) {
    minX = Math.min(minX, NX[i]); maxX = Math.max(maxX, NX[i]);
    minY = Math.min(minY, NY[i]); maxY = Math.max(maxY, NY[i]);
  }

  // ------------------------------------------------------------------ data per strategy
  function prepare(S) {
    const n = S.a.length;
    const ts = new Float64Array(n), te = new Float64Array(n);
    const b1 = new Float64Array(n), b0 = new Float64Array(n);
    const drones = [];
    let r = 0;
    for (let k = 0; k < S.drones.length; k++) {
      let prevEnd = 0;
      const lo = r;
      for (let j = 0; j < S.count[k]; j++, r++) {
        ts[r] = (j === 0 ? S.gap[r] : prevEnd + S.gap[r]);
        te[r] = ts[r] + S.dur[r];
        prevEnd = te[r];
      }
      drones.push({ id: S.drones[k], lo: lo, hi: r, node0: S.node0[k], bat0: S.bat0[k] * qb,
                    cs: S.charge[k][0].map(v => v * qt), ce: S.charge[k][1].map(v => v * qt) });
    }
    for (let i = 0; i < n; i++) {
      ts[i] *= qt; te[i] *= qt; b1[i] = S.bat[i] * qb;
      b0[i] = Math.min(b1[i] + D.cons * (te[i] - ts[i]) / 60, 100);
    }
    const order = Array.from({ length: n }, (_, i) => i).sort((x, y) => te[x] - te[y] || x - y);
    const endT = new Float64Array(n), cum = new Float64Array(n + 1);
    for (let j = 0; j < n; j++) { endT[j] = te[order[j]]; cum[j + 1] = cum[j] + S.g[order[j]] * qg; }
    const merges = S.merges.map(m => ({ t: m[0] * qt, members: S.clusters[m[1]] }));
    const P = S.parcels;
    return { S: S, ts: ts, te: te, b0: b0, b1: b1, drones: drones, order: order, endT: endT, cum: cum,
             merges: merges, horizon: S.horizon * qt,
             parcels: P.o.map((o, i) => ({ o: o, d: P.d[i], rel: P.rel[i] * qt,
               pick: P.pick[i] < 0 ? Infinity : P.pick[i] * qt,
               del: P.del[i] < 0 ? Infinity : P.del[i] * qt })),
             last: new Float64Array(nSegs).fill(-Infinity), ptr: 0 };
  }
  const runs = D.strategies.map(prepare);

  // Last index i in [lo, hi) with arr[i] <= t, or lo - 1.
  function lastLE(arr, lo, hi, t) {
    let a = lo, b = hi;
    while (a < b) { const m = (a + b) >> 1; if (arr[m] <= t) a = m + 1; else b = m; }
    return a - 1;
  }

  // Mirrors DroneTracks.state_at in fleetwatch/viz/states.py.
  function stateAt(R, t) {
    const S = R.S, out = [];
    for (const dr of R.drones) {
      const i = lastLE(R.ts, dr.lo, dr.hi, t);
      let x, y, state = "idle", bat, parcel = -1;
      if (i < dr.lo) {
        x = NX[dr.node0]; y = NY[dr.node0]; bat = dr.bat0;
        if (dr.hi > dr.lo && S.leg[dr.lo] === "1") parcel = S.p[dr.lo];
      } else if (t < R.te[i]) {
        const dur = R.te[i] - R.ts[i], f = dur > 0 ? (t - R.ts[i]) / dur : 1;
        const a = S.a[i], b = S.b[i];
        x = NX[a] + f * (NX[b] - NX[a]); y = NY[a] + f * (NY[b] - NY[a]);
        state = LEGS[+S.leg[i]]; bat = R.b0[i] + f * (R.b1[i] - R.b0[i]); parcel = S.p[i];
      } else {
        const b = S.b[i]; x = NX[b]; y = NY[b]; bat = R.b1[i];
        const nxt = i + 1 < dr.hi ? i + 1 : -1;
        const j = lastLE(dr.cs, 0, dr.cs.length, t);
        if (j >= 0 && dr.cs[j] >= R.te[i] && (j >= dr.ce.length || t < dr.ce[j])) {
          state = "charging";
          const end = j < dr.ce.length ? dr.ce[j] : Infinity;
          const target = nxt >= 0 ? R.b0[nxt] : 100;
          if (isFinite(end) && end > dr.cs[j]) {
            const g = Math.min(Math.max((t - dr.cs[j]) / (end - dr.cs[j]), 0), 1);
            bat = R.b1[i] + g * (target - R.b1[i]);
          }
        }
        if (nxt >= 0 && S.leg[nxt] === "1") parcel = S.p[nxt];
      }
      out.push({ drone: dr.id, x: x, y: y, state: state, battery: bat, parcel: parcel });
    }
    return out;
  }

  // Last-visit times at t, updated incrementally (rebuilt when time goes back).
  function lastVisit(R, t) {
    let k = lastLE(R.endT, 0, R.endT.length, t) + 1;
    if (k < R.ptr) { R.last.fill(-Infinity); R.ptr = 0; }
    for (let j = R.ptr; j < k; j++) {
      const i = R.order[j], s = R.S.seg[i];
      if (R.te[i] > R.last[s]) R.last[s] = R.te[i];
    }
    R.ptr = k;
    return R.last;
  }
  function gainAt(R, t) { return R.cum[lastLE(R.endT, 0, R.endT.length, t) + 1]; }

  // ------------------------------------------------------------------ view
  const canvas = document.getElementById("map"), ctx = canvas.getContext("2d");
  const tip = document.getElementById("tip");
  const slider = document.getElementById("slider"), clock = document.getElementById("clock");
  const playBtn = document.getElementById("play"), speedSel = document.getElementById("speed");
  const stratSel = document.getElementById("strategy");
  const toggles = { disks: document.getElementById("tog-disks"), ages: document.getElementById("tog-ages"),
                    parcels: document.getElementById("tog-parcels") };
  let cur = 0, time = 0, playing = false, speed = 30, last = null, dirty = true, hoverId = null;
  let view = { s: 1, ox: 0, oy: 0, w: 0, h: 0 };
  let positions = [];
  const base = document.createElement("canvas");

  for (const R of runs) {
    const o = document.createElement("option"); o.value = R.S.name; o.textContent = R.S.name;
    stratSel.appendChild(o);
  }
  document.getElementById("legend").innerHTML = ["pickup", "deliver", "charge", "charging", "idle"]
    .map(k => '<span style="background:' + C.legs[k] + '"></span>' + k).join("") +
    '<br><b style="color:' + C.origin + '">&#9650;</b> parcel origin ' +
    '<b style="color:' + C.destination + '">&#9632;</b> destination ' +
    '<b style="color:' + C.fresh + '">&#9473;&#9473;</b> flown segment (fades over ' +
    Math.round(D.fade / 60) + ' min) ' +
    '<b style="color:' + C.highlight + '">&#9675;</b> merging cluster (20 s)';

  function sx(x) { return view.ox + x * view.s; }
  function sy(y) { return view.oy - y * view.s; }

  function resize() {
    const dpr = window.devicePixelRatio || 1, r = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(r.width * dpr));
    canvas.height = Math.max(1, Math.round(r.height * dpr));
    const W = canvas.width, H = canvas.height, pad = 20 * dpr;
    const s = Math.min((W - 2 * pad) / Math.max(maxX - minX, 1), (H - 2 * pad) / Math.max(maxY - minY, 1));
    view = { s: s, ox: (W - s * (maxX - minX)) / 2 - s * minX, oy: (H + s * (maxY - minY)) / 2 + s * minY,
             w: W, h: H, dpr: dpr };
    base.width = W; base.height = H;
    const b = base.getContext("2d");
    b.fillStyle = "#ffffff"; b.fillRect(0, 0, W, H);
    b.strokeStyle = C.network; b.lineWidth = 1 * dpr; b.lineCap = "round"; b.beginPath();
    for (let k = 0; k < nSegs; k++) {
      const u = D.segs[2 * k], v = D.segs[2 * k + 1];
      b.moveTo(sx(NX[u]), sy(NY[u])); b.lineTo(sx(NX[v]), sy(NY[v]));
    }
    b.stroke();
    dirty = true;
  }

  function draw() {
    const R = runs[cur], dpr = view.dpr;
    ctx.drawImage(base, 0, 0);
    if (toggles.ages.checked) {
      const lv = lastVisit(R, time), bins = 6, paths = [];
      for (let k = 0; k < bins; k++) paths.push([]);
      for (let k = 0; k < nSegs; k++) {
        const fresh = 1 - (time - lv[k]) / D.fade;
        if (fresh > 0) paths[Math.min(bins - 1, Math.floor(fresh * bins))].push(k);
      }
      ctx.strokeStyle = C.fresh; ctx.lineCap = "round";
      for (let k = 0; k < bins; k++) {
        if (!paths[k].length) continue;
        ctx.globalAlpha = (k + 1) / bins; ctx.lineWidth = (1 + 2.5 * (k + 1) / bins) * dpr;
        ctx.beginPath();
        for (const s of paths[k]) {
          const u = D.segs[2 * s], v = D.segs[2 * s + 1];
          ctx.moveTo(sx(NX[u]), sy(NY[u])); ctx.lineTo(sx(NX[v]), sy(NY[v]));
        }
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }
    ctx.fillStyle = C.station;
    for (const n of D.stations) {
      const x = sx(NX[n]), y = sy(NY[n]), r = 5 * dpr;
      ctx.fillRect(x - r, y - r / 3, 2 * r, 2 * r / 3); ctx.fillRect(x - r / 3, y - r, 2 * r / 3, 2 * r);
    }
    if (toggles.parcels.checked) {
      ctx.strokeStyle = "#000"; ctx.lineWidth = 0.6 * dpr;
      for (const p of R.parcels) {
        if (p.rel > time) continue;
        if (time < p.pick) {
          const x = sx(NX[p.o]), y = sy(NY[p.o]), r = 4.5 * dpr;
          ctx.fillStyle = C.origin; ctx.beginPath(); ctx.moveTo(x, y - r); ctx.lineTo(x + r, y + r);
          ctx.lineTo(x - r, y + r); ctx.closePath(); ctx.fill(); ctx.stroke();
        }
        if (time < p.del) {
          const x = sx(NX[p.d]), y = sy(NY[p.d]), r = 3.5 * dpr;
          ctx.fillStyle = C.destination; ctx.fillRect(x - r, y - r, 2 * r, 2 * r);
          ctx.strokeRect(x - r, y - r, 2 * r, 2 * r);
        }
      }
    }
    positions = stateAt(R, time);
    const index = new Map(positions.map((p, i) => [p.drone, i]));
    const ringed = new Set();
    ctx.strokeStyle = C.highlight; ctx.lineWidth = 2 * dpr;
    for (const m of R.merges) {
      if (m.t > time + 1e-6 || m.t <= time - 20) continue;  // 1e-6: decisecond rounding
      const pts = m.members.filter(d => index.has(d)).map(d => positions[index.get(d)]);
      m.members.forEach(d => ringed.add(d));
      ctx.beginPath();
      // Members in range of each other: the cluster's communication graph.
      for (let a = 0; a < pts.length; a++) for (let b = a + 1; b < pts.length; b++) {
        if (Math.hypot(pts[a].x - pts[b].x, pts[a].y - pts[b].y) > D.commRange) continue;
        ctx.moveTo(sx(pts[a].x), sy(pts[a].y)); ctx.lineTo(sx(pts[b].x), sy(pts[b].y));
      }
      ctx.stroke();
    }
    const rr = D.commRange * view.s;
    for (const p of positions) {
      const isRing = ringed.has(p.drone);
      if (!toggles.disks.checked && !isRing) continue;
      ctx.beginPath(); ctx.arc(sx(p.x), sy(p.y), rr, 0, 2 * Math.PI);
      if (toggles.disks.checked) { ctx.fillStyle = "rgba(0,114,178,0.06)"; ctx.fill(); }
      ctx.strokeStyle = isRing ? C.highlight : "rgba(90,90,90,0.6)";
      ctx.lineWidth = (isRing ? 2 : 0.7) * dpr; ctx.stroke();
    }
    for (const p of positions) {
      ctx.beginPath(); ctx.arc(sx(p.x), sy(p.y), (p.drone === hoverId ? 7 : 5) * dpr, 0, 2 * Math.PI);
      ctx.fillStyle = C.legs[p.state] || C.legs.idle; ctx.fill();
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1 * dpr; ctx.stroke();
    }
    const mm = Math.floor(time / 60), ss = Math.floor(time % 60);
    clock.textContent = "t = " + String(mm).padStart(2, "0") + ":" + String(ss).padStart(2, "0") +
      " / " + Math.round(R.horizon / 60) + " min · info gain " +
      Math.round(gainAt(R, time)).toLocaleString("en");
    dirty = false;
  }

  function setTime(t) {
    time = Math.min(Math.max(+t || 0, 0), runs[cur].horizon);
    slider.value = String(time); dirty = true; updateTip();
  }
  function setStrategy(name) {
    const k = runs.findIndex(R => R.S.name === name);
    if (k < 0) throw new Error("no strategy " + name);
    cur = k; stratSel.value = name; slider.max = String(runs[cur].horizon); setTime(time);
  }
  function setPlaying(on) {
    playing = on; last = null; playBtn.innerHTML = on ? "&#10074;&#10074; pause" : "&#9654; play";
  }
  function tipText(p) {
    return "drone " + p.drone + "\nstate: " + p.state + "\nbattery: " + p.battery.toFixed(1) + " %" +
      "\nparcel: " + (p.parcel >= 0 ? p.parcel : "none");
  }
  function updateTip() {
    if (hoverId === null) { tip.style.display = "none"; return; }
    const p = stateAt(runs[cur], time).find(q => q.drone === hoverId);
    if (!p) { tip.style.display = "none"; return; }
    tip.textContent = tipText(p); tip.style.display = "block";
    tip.style.left = (sx(p.x) / view.dpr + 12) + "px"; tip.style.top = (sy(p.y) / view.dpr + 12) + "px";
  }

  canvas.addEventListener("mousemove", ev => {
    const r = canvas.getBoundingClientRect(), dpr = view.dpr;
    const mx = (ev.clientX - r.left) * dpr, my = (ev.clientY - r.top) * dpr;
    let best = null, bd = 10 * dpr;
    for (const p of positions) {
      const d = Math.hypot(sx(p.x) - mx, sy(p.y) - my);
      if (d < bd) { bd = d; best = p.drone; }
    }
    if (best !== hoverId) { hoverId = best; dirty = true; }
    updateTip();
  });
  canvas.addEventListener("mouseleave", () => { hoverId = null; dirty = true; updateTip(); });
  slider.addEventListener("input", () => { setPlaying(false); setTime(+slider.value); });
  playBtn.addEventListener("click", () => {
    if (!playing && time >= runs[cur].horizon) setTime(0);
    setPlaying(!playing);
  });
  speedSel.addEventListener("change", () => { speed = +speedSel.value; });
  stratSel.addEventListener("change", () => setStrategy(stratSel.value));
  for (const k in toggles) toggles[k].addEventListener("change", () => { dirty = true; });
  window.addEventListener("resize", resize);

  function frame(now) {
    if (playing) {
      if (last !== null) {
        setTime(time + (now - last) / 1000 * speed);
        if (time >= runs[cur].horizon) setPlaying(false);
      }
      last = now;
    }
    if (dirty) draw();
    requestAnimationFrame(frame);
  }

  window.fleetwatchReplay = {
    setTime: t => { setTime(t); draw(); },
    getTime: () => time,
    horizon: () => runs[cur].horizon,
    getDronePositions: () => stateAt(runs[cur], time).map(p => ({
      drone: p.drone, x: p.x + D.origin[0], y: p.y + D.origin[1], state: p.state,
      battery: p.battery, parcel: p.parcel })),
    getInfoGain: () => gainAt(runs[cur], time),
    strategies: () => runs.map(R => R.S.name),
    setStrategy: name => { setStrategy(name); draw(); },
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    isPlaying: () => playing,
    setSpeed: x => { speed = +x; },
    setToggle: (name, on) => { toggles[name].checked = !!on; draw(); },
    screenPosition: id => {
      const p = stateAt(runs[cur], time).find(q => q.drone === id);
      return p ? { x: sx(p.x) / view.dpr, y: sy(p.y) / view.dpr } : null;
    },
    hover: id => {
      hoverId = id; draw(); updateTip();
      return tip.style.display === "none" ? "" : tip.textContent;
    },
    ready: false,
  };
  resize();
  const first = runs.some(R => R.S.name === "decentralized") ? "decentralized" : runs[runs.length - 1].S.name;
  setStrategy(first);
  draw();
  window.fleetwatchReplay.ready = true;
  requestAnimationFrame(frame);
})();
</script>
</body>
</html>
"""

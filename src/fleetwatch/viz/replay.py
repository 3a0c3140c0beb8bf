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
from importlib import resources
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


def _template() -> str:
    # Package data, so that the page is HTML/JavaScript that editors and linters see.
    return resources.files("fleetwatch.viz").joinpath("replay.html").read_text(encoding="utf-8")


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
        _template()
        .replace("__TITLE__", title)
        .replace("__COLORS__", json.dumps(colors))
        .replace("__DATA__", data)
    )


def write_replay(run: RunFolder, out: str | Path, strategies: list[str] | None = None) -> Path:
    """Write the replay page to ``out`` and return its path."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(replay_html(run, strategies), encoding="utf-8")
    return path

"""Run every bad-input case of the command line and write the table docs/errors.md.

Run from the repository root::

    python bench/cli_errors.py                  # all cases; writes docs/errors.md
    python bench/cli_errors.py --only sweep     # cases whose group, kind or command match
    python bench/cli_errors.py --no-write       # print the table, do not write it

Each case writes its bad input into a fresh folder and runs ``python -m fleetwatch …``
there (this tree's ``src`` first on the path), so messages show relative paths. A case
is *clean* when the command exits with code 2 and prints exactly one line
``fleetwatch: error: …`` (one-line ``fleetwatch: warning:`` lines aside) and no
traceback. The script exits with 1 when a case is not clean, listing them, so it can be
re-run after merging; cases another branch is fixing are marked *pending* in the table.
Uses loopback addresses only (the Ray cases); no network access.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
TINY_NODES = (ROOT / "tests" / "data" / "tiny_nodes.csv").read_text(encoding="utf-8")
TINY_EDGES = (ROOT / "tests" / "data" / "tiny_edges.csv").read_text(encoding="utf-8")
TINY_OSM = (ROOT / "tests" / "data" / "tiny.osm").read_text(encoding="utf-8")

Files = Mapping[str, str | bytes]


@dataclass(frozen=True)
class Case:
    """One bad input: the files it needs, the command, what the fix is waiting for.

    ``needs`` names fixtures copied into the case folder first: ``run`` (a run folder,
    ``./run``), ``res`` (a sweep's results, ``./res``), ``inst`` (a planning instance,
    ``./inst.json``); ``edit`` then changes them (e.g. a field of the instance).
    """

    group: str
    kind: str
    argv: tuple[str, ...]
    files: Files = field(default_factory=dict)
    needs: tuple[str, ...] = ()
    edit: Callable[[Path], None] | None = None
    pending: str = ""


@dataclass
class Outcome:
    """What one case did."""

    case: Case
    code: int
    lines: list[str]
    traceback: bool

    @property
    def clean(self) -> bool:
        """Exit 2, one error line, no traceback."""
        return (
            self.code == 2
            and not self.traceback
            and len(self.lines) == 1
            and self.lines[0].startswith("fleetwatch: error: ")
        )

    @property
    def status(self) -> str:
        """``ok`` or what is wrong, in capitals."""
        if self.clean:
            return "ok"
        if self.traceback:
            return "TRACEBACK"
        if self.code == 0:
            return "EXIT 0 (accepted)"
        if self.lines and self.lines[-1].startswith("fleetwatch: internal error"):
            return f"INTERNAL ERROR (exit {self.code})"
        if len(self.lines) != 1:
            return f"{len(self.lines)} LINES (exit {self.code})"
        return f"EXIT {self.code}"


# --------------------------------------------------------------------------- inputs
def _edges(rows: str, header: str = "u,v,length_m") -> dict[str, str]:
    return {"bad_nodes.csv": TINY_NODES, "bad_edges.csv": f"{header}\n{rows}"}


def _nodes(text: str) -> dict[str, str]:
    return {"bad_nodes.csv": text, "bad_edges.csv": TINY_EDGES}


def _graphml(nodes: str, edges: str) -> dict[str, str]:
    return {
        "bad.graphml": (
            '<?xml version="1.0" encoding="UTF-8"?>\n'
            '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">\n'
            '<key id="x" for="node" attr.name="x" attr.type="string"/>\n'
            '<key id="y" for="node" attr.name="y" attr.type="string"/>\n'
            '<key id="length" for="edge" attr.name="length" attr.type="string"/>\n'
            f'<graph edgedefault="directed">\n{nodes}{edges}</graph>\n</graphml>\n'
        )
    }


def _gnode(i: int, x: str = "0", y: str = "0") -> str:
    return f'<node id="{i}"><data key="x">{x}</data><data key="y">{y}</data></node>\n'


def _gedge(u: int, v: int, length: str = "100") -> str:
    return f'<edge source="{u}" target="{v}"><data key="length">{length}</data></edge>\n'


GOOD_NODES = _gnode(1) + _gnode(2, "100")


def _config(text: str, **more: str) -> dict[str, str]:
    return {"bad.toml": text, **more}


def _sweep(text: str) -> dict[str, str]:
    return {"bad.toml": '[sweep]\nname = "bad"\n' + text}


ONE_RUN_SWEEP = '[sweep]\nname = "one"\n[base.fleet]\nn_drones = 2\n[base.demand]\nn_parcels = 2\n'
ONE_RUN_SWEEP += '[grid]\nstrategy = ["shortest"]\nseeds = 1\n'


def _instance(change: Callable[[dict[str, Any]], Any]) -> Callable[[Path], None]:
    def edit(folder: Path) -> None:
        path = folder / "inst.json"
        data = json.loads(path.read_text(encoding="utf-8"))
        replaced = change(data)
        path.write_text(json.dumps(data if replaced is None else replaced), encoding="utf-8")

    return edit


def _set_drone(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def change(d: dict[str, Any]) -> None:
        d["drones"][0][key] = value

    return change


def _set_segments(index: int, value: Any) -> Callable[[dict[str, Any]], None]:
    """Set column ``index`` (u, v, length…) of the first network segment."""

    def change(d: dict[str, Any]) -> None:
        segs = d["network"]["segments"]
        if isinstance(segs, dict):
            key = list(segs)[index]
            segs[key][0] = value
        else:
            segs[0][index] = value

    return change


def _run_edit(action: Callable[[Path], None]) -> Callable[[Path], None]:
    def edit(folder: Path) -> None:
        action(folder / "run")

    return edit


def _rm(rel: str) -> Callable[[Path], None]:
    def act(run: Path) -> None:
        target = run / rel
        if target.is_dir():
            shutil.rmtree(target)
        else:
            target.unlink()

    return act


def _write(rel: str, text: str) -> Callable[[Path], None]:
    def act(run: Path) -> None:
        (run / rel).write_text(text, encoding="utf-8")

    return act


def _parquet_without_columns(run: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"x": [1, 2]}), run / "shortest" / "trajectory.parquet")


def _corrupt_result(folder: Path) -> None:
    (f,) = sorted((folder / "res" / "runs").glob("*.parquet"))
    f.write_bytes(b"not parquet")


def _empty_results(folder: Path) -> None:
    for f in (folder / "res" / "runs").glob("*.parquet"):
        f.unlink()


def cases() -> list[Case]:
    """Every bad-input case, grouped as docs/errors.md lists them."""
    c: list[Case] = []

    def add(group: str, kind: str, *argv: str, **kw: Any) -> None:
        c.append(Case(group, kind, tuple(argv), **kw))

    # ---------------------------------------------------------------- arguments
    g = "Command-line arguments"
    s = {"s.toml": ONE_RUN_SWEEP}
    add(g, "unknown command", "fly")
    add(g, "unknown option", "run", "--bogus")
    add(g, "option without its value", "run", "--out")
    add(g, "non-integer --seed", "run", "--seed", "x")
    add(g, "unknown --strategy", "run", "--strategy", "nope")
    add(g, "unknown --planner", "run", "--planner", "nope")
    add(g, "--drones 0", "run", "--drones", "0", "--quiet")
    add(g, "--parcels -1", "run", "--parcels", "-1", "--quiet")
    add(g, "--network names nothing known", "run", "--network", "nowhere", "--quiet")
    add(g, "--config file missing", "run", "--config", "missing.toml")
    add(g, "sweep without a file or --example", "sweep")
    add(g, "sweep with a file and --example", "sweep", "s.toml", "--example", "table1_10seeds", files=s)
    add(g, "unknown --example sweep", "sweep", "--example", "nope")
    add(g, "--workers 0", "sweep", "s.toml", "--workers", "0", files=s)
    add(g, "--timeout 0", "sweep", "s.toml", "--timeout", "0", files=s)
    add(g, "--ray-timeout 0", "sweep", "s.toml", "--ray", "127.0.0.1:1", "--ray-timeout", "0", files=s)
    add(g, "--ray address where nothing listens", "sweep", "s.toml", "--ray", "127.0.0.1:1", files=s)
    add(g, "--ray address without a port number", "sweep", "s.toml", "--ray", "127.0.0.1:x", files=s)
    add(g, "report --confidence 1.5", "report", "res", "--confidence", "1.5", needs=("res",))
    add(g, "report --confidence 0", "report", "res", "--confidence", "0", needs=("res",))
    add(g, "plot --format gif", "plot", "run", "--format", "gif", needs=("run",))
    add(g, "plot unknown --strategy", "plot", "run", "--strategy", "nope", needs=("run",))
    add(g, "plot --cluster that does not exist", "plot", "run", "--cluster", "999", needs=("run",))
    add(g, "animate unknown --strategy", "animate", "run", "--strategy", "nope", needs=("run",))
    add(g, "animate --out with an unknown suffix", "animate", "run", "--out", "a.avi", needs=("run",))
    add(g, "animate --fps 0", "animate", "run", "--fps", "0", "--out", "a.gif", needs=("run",))
    add(g, "animate --max-frames 1", "animate", "run", "--max-frames", "1", "--out", "a.gif", needs=("run",))
    add(g, "replay unknown --strategy", "replay", "run", "--strategy", "nope", needs=("run",))
    add(g, "plan without an instance or --example", "plan")
    add(g, "plan --example --drones 0", "plan", "--example", "out.json", "--drones", "0")
    add(g, "plan unknown --planner", "plan", "inst.json", "--planner", "nope", needs=("inst",))
    add(g, "plan --time-limit 0", "plan", "inst.json", "--time-limit", "0", needs=("inst",))
    add(g, "plan --threads 0", "plan", "inst.json", "--threads", "0", needs=("inst",))
    add(
        g,
        "plan --example into a missing folder",
        "plan",
        "--example",
        "missing/out.json",
        pending="plan --example creates or refuses the folder (plan helper)",
    )
    add(g, "unknown network action", "network", "bogus")
    add(g, "network plot --out .svg", "network", "plot", "--out", "net.svg")
    add(g, "network plot unknown --beta", "network", "plot", "--beta", "nope", "--out", "n.png")
    add(g, "network plot --beta csv: file missing", "network", "plot", "--beta", "csv:b.csv", "--out",
        "n.png")  # fmt: skip
    add(g, "network plot --beta csv: bad value", "network", "plot", "--beta", "csv:b.csv", "--out", "n.png",
        files={"b.csv": "segment,beta\n0,lots\n"})  # fmt: skip
    add(g, "network plot --beta csv: wrong columns", "network", "plot", "--beta", "csv:b.csv", "--out",
        "n.png", files={"b.csv": "seg,b\n0,1\n"})  # fmt: skip

    # ---------------------------------------------------------------- outputs
    g = "Output paths"
    taken = {"taken": "a file\n"}
    add(g, "run --out is a file", "run", "--quiet", "--out", "taken", files=taken)
    add(g, "sweep --out is a file", "sweep", "s.toml", "--out", "taken", files={**s, **taken})
    add(g, "plot --out is a file", "plot", "run", "--out", "taken", files=taken, needs=("run",))
    add(g, "report --out is a file", "report", "res", "--out", "taken", files=taken, needs=("res",))
    add(g, "replay --out is a folder", "replay", "run", "--out", "run", needs=("run",))
    add(g, "animate --out is a folder", "animate", "run", "--out", "run", needs=("run",))
    add(g, "run --out below a file", "run", "--quiet", "--out", "taken/r", files=taken)
    add(g, "sweep --out below a file", "sweep", "s.toml", "--out", "taken/r", files={**s, **taken})
    add(g, "plot --out below a file", "plot", "run", "--out", "taken/f", files=taken, needs=("run",))
    add(g, "report --out below a file", "report", "res", "--out", "taken/r", files=taken, needs=("res",))
    add(g, "replay --out below a file", "replay", "run", "--out", "taken/r.html", files=taken, needs=("run",))
    add(g, "animate --out below a file", "animate", "run", "--out", "taken/a.gif", files=taken,
        needs=("run",))  # fmt: skip
    add(g, "network plot --out below a file", "network", "plot", "--out", "taken/n.png", files=taken)
    add(g, "plan --example names a folder", "plan", "--example", "run", needs=("run",))

    # ---------------------------------------------------------------- network loaders
    g = "Network loaders (any command's --network)"

    def net(kind: str, spec: str, files: Files | None = None, pending: str = "") -> None:
        add(g, kind, "network", "info", "--network", spec, files=files or {}, pending=pending)

    net("CSV file missing", "missing_edges.csv")
    net("folder without a CSV pair", "empty", {"empty/readme.txt": "no network here\n"})
    net("folder with two CSV pairs", "two", {
        "two/a_nodes.csv": TINY_NODES, "two/a_edges.csv": TINY_EDGES,
        "two/b_nodes.csv": TINY_NODES, "two/b_edges.csv": TINY_EDGES,
    })  # fmt: skip
    net("file of an unknown type", "roads.shp", {"roads.shp": "binary\n"})
    net("CSV file that pairs with nothing", "roads.csv", {"roads.csv": TINY_EDGES})
    net("nodes file of the pair missing", "bad_edges.csv", {"bad_edges.csv": TINY_EDGES})
    net("empty edges file", "bad_edges.csv", {"bad_nodes.csv": TINY_NODES, "bad_edges.csv": ""})
    net("edges file not UTF-8", "bad_edges.csv", {"bad_nodes.csv": TINY_NODES, "bad_edges.csv": b"u,v\xff\n"})
    net("edges header without rows", "bad_edges.csv", _edges(""))
    net("edges without a length column", "bad_edges.csv", _edges("10,11,0.1\n", "u,v,len_km"))
    net("edges row with too many fields", "bad_edges.csv", _edges("10,11,100,9\n"))
    net("edges length empty", "bad_edges.csv", _edges("10,11,\n"))
    net("edges length not a number", "bad_edges.csv", _edges("10,11,far\n"))
    net("edges length negative", "bad_edges.csv", _edges("10,11,-5\n"))
    net("edges length zero", "bad_edges.csv", _edges("10,11,0\n"))
    net("edges length infinite", "bad_edges.csv", _edges("10,11,inf\n"))
    net("edge names an unknown node", "bad_edges.csv", _edges("10,11,100\n10,99,100\n"))
    net("every edge a self-loop", "bad_edges.csv", _edges("10,10,5\n11,11,5\n"))
    net("empty nodes file", "bad_edges.csv", _nodes(""))
    net("nodes without a y column", "bad_edges.csv", _nodes("id,x\n10,0\n"))
    net("node x not a number", "bad_edges.csv", _nodes(TINY_NODES.replace("10,0.0,0.0", "10,west,0.0")))
    net("node id twice", "bad_edges.csv", _nodes(TINY_NODES + "10,5.0,5.0\n"))
    net("latitude out of range", "bad_edges.csv", _nodes("id,lat,lon\n" + "".join(
        f"{i},{95 + i / 100},2.1\n" for i in range(10, 16))))  # fmt: skip
    net("GraphML not XML", "bad.graphml", {"bad.graphml": "this is not xml"})
    net("GraphML without nodes", "bad.graphml", _graphml("", ""))
    net("GraphML node without x", "bad.graphml", _graphml('<node id="1"/>' + _gnode(2), _gedge(1, 2)))
    net("GraphML node x not a number", "bad.graphml", _graphml(_gnode(1, "east") + _gnode(2), _gedge(1, 2)))
    net("GraphML without edges", "bad.graphml", _graphml(GOOD_NODES, ""))
    net("GraphML edge length not a number", "bad.graphml", _graphml(GOOD_NODES, _gedge(1, 2, "long")))
    net("OSM file not XML", "bad.osm", {"bad.osm": "this is not xml"})
    net(
        "OSM file without highway ways",
        "bad.osm",
        {"bad.osm": TINY_OSM.replace('k="highway"', 'k="building"')},
        pending="the .osm loader names the missing highway ways (network helper)",
    )
    net("place: without a query", "place:")

    # ---------------------------------------------------------------- config
    g = "Parameter file (run --config)"

    def cfg(kind: str, text: str, pending: str = "", **more: str) -> None:
        add(g, kind, "run", "--quiet", "--config", "bad.toml", files=_config(text, **more), pending=pending)

    od = "origin,destination,release_s\n"
    cfg("not valid TOML", "[fleet\n")
    cfg("unknown section", "[wings]\nn = 2\n")
    cfg("unknown key in a section", "[fleet]\nwings = 2\n")
    cfg("unknown top-level key", 'colour = "red"\n')
    cfg("section that is not a table", "fleet = 3\n")
    cfg("integer key given text", '[fleet]\nn_drones = "many"\n')
    cfg("integer key given a float", "[fleet]\nn_drones = 2.5\n")
    cfg("number below its range", "[fleet]\nn_drones = 0\n")
    cfg("number above its range", "[fleet]\nbattery_init_max_pct = 150.0\n")
    cfg("negative speed", "[fleet]\nspeed_mps = -8.0\n")
    cfg("unknown choice", '[planner]\nplanner = "quantum"\n')
    cfg("unknown dispatch rule", '[simulation]\ndispatch = "random"\n')
    cfg("battery minimum above maximum", "[fleet]\nbattery_init_min_pct = 80.0\nbattery_init_max_pct = 4.0\n")
    cfg("trip minimum above maximum", "[demand]\nmin_trip_m = 3000.0\nmax_trip_m = 1000.0\n")
    cfg("unknown strategy", '[simulation]\nstrategies = ["teleport"]\n')
    cfg("no strategy", "[simulation]\nstrategies = []\n")
    cfg("a strategy twice", '[simulation]\nstrategies = ["shortest", "shortest"]\n')
    cfg("strategies not a list", '[simulation]\nstrategies = "shortest"\n')
    cfg("unknown β source", '[information]\nbeta = "sunny"\n')
    cfg("β CSV file missing", '[information]\nbeta = "csv:b.csv"\n')
    cfg("saturation time zero", "[information]\nsaturation_s = 0.0\n")
    cfg("seed not an integer", 'seed = "x"\n')
    cfg("network not a string", "network = 5\n")
    cfg("network file missing", 'network = "missing_edges.csv"\n')
    cfg("time limit negative", "[planner]\ntime_limit_s = -1.0\n")
    cfg("planner workers zero", "[simulation]\nplanner_workers = 0\n")
    cfg("order CSV missing", '[demand]\nod_csv = "od.csv"\n')
    cfg("order CSV without rows", '[demand]\nod_csv = "od.csv"\n', **{"od.csv": od})
    cfg("order CSV unknown node", '[demand]\nod_csv = "od.csv"\n', **{"od.csv": od + "nowhere,1,0\n"})
    cfg("order CSV origin = destination", '[demand]\nod_csv = "od.csv"\n', **{"od.csv": od + "5,5,0\n"})
    cfg("order CSV release not a number", '[demand]\nod_csv = "od.csv"\n', **{"od.csv": od + "5,6,soon\n"})
    cfg("order CSV release negative", '[demand]\nod_csv = "od.csv"\n', **{"od.csv": od + "5,6,-3\n"})
    cfg("charging station not in the network", "[fleet]\ncharging_station_nodes = [999999]\n")

    # ---------------------------------------------------------------- instances
    g = "Planning instance (plan INSTANCE.json)"

    def inst(kind: str, change: Callable[[dict[str, Any]], Any], pending: str = "") -> None:
        add(g, kind, "plan", "inst.json", "--planner", "fast", needs=("inst",), edit=_instance(change),
            pending=pending)  # fmt: skip

    add(g, "instance file missing", "plan", "missing.json")
    add(g, "instance not JSON", "plan", "bad.json", files={"bad.json": "{not json"})
    inst("JSON list, not an object", lambda d: [d])
    inst("not a fleetwatch instance", lambda d: d.pop("format"))
    inst("unknown format version", lambda d: d.update(version=99),
         pending="instance versions are checked (planner helper)")  # fmt: skip
    inst("drones field missing", lambda d: d.pop("drones"))
    inst("network field missing", lambda d: d.pop("network"))
    inst("speed not a number", lambda d: d.update(speed_mps="fast"))
    inst("speed zero", lambda d: d.update(speed_mps=0))
    inst("drone origin not in the network", _set_drone("origin", 999999))
    inst("drone destination not in the network", _set_drone("destination", -1))
    inst("drone offset negative", _set_drone("offset_s", -5.0))
    inst("drone budget infinite", _set_drone("budget_s", float("inf")))
    inst("drone field missing", lambda d: d["drones"][0].pop("budget_s"))
    inst("belief of the wrong length", lambda d: d["segments"].update(last_visit=[0.0]))
    inst("β of the wrong length", lambda d: d["segments"].update(beta=[0.001]))
    inst("network without segments", lambda d: d["network"].update(segments=[]))
    inst("segment names a node outside the network", _set_segments(1, 999999))
    inst("segment is a self-loop", lambda d: _self_loop(d))
    inst("segment length zero", _set_segments(2, 0.0))

    # ---------------------------------------------------------------- sweeps
    g = "Sweep file (sweep SWEEP.toml)"

    def swp(kind: str, text: str, raw: bool = False) -> None:
        add(g, kind, "sweep", "bad.toml", "--dry-run", files={"bad.toml": text} if raw else _sweep(text))

    add(g, "sweep file missing", "sweep", "missing.toml", "--dry-run")
    swp("not valid TOML", "[grid\n")
    swp("unknown top-level table", "[extras]\nx = 1\n")
    swp("[sweep] not a table", "sweep = 3\n", raw=True)
    swp("unknown key in [sweep]", 'owner = "me"\n')
    swp("sweep name not a string", "[sweep]\nname = 3\n", raw=True)
    swp("[base] not a table", "base = 3\n[grid]\nseeds = 1\n", raw=True)
    swp("[grid] not a table", "grid = 3\n", raw=True)
    swp("points not an array of tables", "points = 3\n", raw=True)
    swp("key in [grid] and [[points]]", '[grid]\nseeds = 2\nstrategy = ["shortest"]\n[[points]]\nseeds = 1\n')
    swp("unknown parameter in [base]", "[base.fleet]\nwings = 2\n[grid]\nseeds = 1\n")
    swp("bad parameter value in [base]", "[base.fleet]\nn_drones = 0\n[grid]\nseeds = 1\n")
    swp("grid value not a list", '[grid]\nseeds = 1\nstrategy = "shortest"\n')
    swp("grid value an empty list", "[grid]\nseeds = 1\nfleet.n_drones = []\n")
    swp("unknown parameter in [grid]", "[grid]\nseeds = 1\nfleet.wings = [1, 2]\n")
    swp("simulation.strategies swept", '[grid]\nseeds = 1\nsimulation.strategies = [["shortest"]]\n')
    swp("seed and seeds together", "[grid]\nseeds = 2\nseed = [1]\n")
    swp("seeds = 0", "[grid]\nseeds = 0\n")
    swp("seeds not a count or list", '[grid]\nseeds = "many"\n')
    swp("several seeds in one point", "[[points]]\nseeds = [1, 2]\n")
    swp("unknown strategy in [grid]", '[grid]\nseeds = 1\nstrategy = ["teleport"]\n')
    swp("grid value out of range", "[grid]\nseeds = 1\nfleet.n_drones = [0, 2]\n")
    swp("grid value of the wrong type", '[grid]\nseeds = 1\nfleet.n_drones = ["two"]\n')

    # ---------------------------------------------------------------- run folders
    g = "Run folder (plot, animate, replay RUN_DIR)"

    def run(kind: str, action: Callable[[Path], None], command: str = "plot") -> None:
        add(g, kind, command, "run", needs=("run",), edit=_run_edit(action))

    add(g, "run folder missing", "plot", "missing")
    add(g, "run folder is a file", "replay", "taken", files=taken)
    add(g, "folder that is not a run folder", "animate", "plain", files={"plain/notes.txt": "hello\n"})
    run("config.toml missing", _rm("config.toml"))
    run("config.toml not valid TOML", _write("config.toml", "[fleet\n"))
    run("config.toml with an unknown key", _write("config.toml", "[fleet]\nwings = 2\n"), "replay")
    run("no finished strategy folder", _rm("shortest"), "replay")
    run("summary.json not JSON", _write("summary.json", "{oops"))
    run("stations.json not JSON", _write("stations.json", "{oops"), "replay")
    run("metrics.json not JSON", _write("shortest/metrics.json", "{oops"), "replay")
    run("trajectory table not Parquet", _write("shortest/trajectory.parquet", "junk"))
    run("trajectory table without its columns", _parquet_without_columns, "replay")
    run("events table not Parquet", _write("shortest/events.parquet", "junk"), "replay")

    # ---------------------------------------------------------------- sweep results
    g = "Sweep results (report RESULTS)"
    add(g, "results folder missing", "report", "missing")
    add(g, "results folder is a file", "report", "taken", files=taken)
    add(g, "results folder without results", "report", "res", needs=("res",), edit=_empty_results)
    add(g, "result file not Parquet", "report", "res", needs=("res",), edit=_corrupt_result)
    return c


def _self_loop(d: dict[str, Any]) -> None:
    segs = d["network"]["segments"]
    if isinstance(segs, dict):
        keys = list(segs)
        segs[keys[1]][0] = segs[keys[0]][0]
    else:
        segs[0][1] = segs[0][0]


# --------------------------------------------------------------------------- running
def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("FLEETWATCH_TRACEBACK", None)
    env["COLUMNS"] = "200"
    return env


def _fleetwatch(argv: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fleetwatch", *argv],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def build_fixtures(root: Path) -> dict[str, Path]:
    """A tiny run folder, a sweep's results and a planning instance, made with the CLI."""
    (root / "one.toml").write_text(ONE_RUN_SWEEP, encoding="utf-8")
    steps = {
        "run": [
            "run",
            "--strategy",
            "shortest",
            "--drones",
            "2",
            "--parcels",
            "2",
            "--out",
            "run",
            "--quiet",
        ],
        "res": ["sweep", "one.toml", "--workers", "1", "--no-progress", "--out", "res"],
        "inst": ["plan", "--example", "inst.json", "--drones", "2", "--seed", "1"],
    }
    for name, argv in steps.items():
        done = _fleetwatch(argv, root)
        if done.returncode != 0:
            raise SystemExit(f"cannot build the {name} fixture: {done.stderr}")
    return {"run": root / "run", "res": root / "res", "inst": root / "inst.json"}


def run_case(case: Case, folder: Path, fixtures: Mapping[str, Path]) -> Outcome:
    """Set up ``case`` in ``folder`` and run it."""
    folder.mkdir(parents=True)
    for name in case.needs:
        src = fixtures[name]
        if src.is_dir():
            shutil.copytree(src, folder / src.name)
        else:
            shutil.copy2(src, folder / src.name)
    for rel, content in case.files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    if case.edit is not None:
        case.edit(folder)
    try:
        done = _fleetwatch(list(case.argv), folder, timeout=120)
    except subprocess.TimeoutExpired:
        return Outcome(case, -1, ["(no answer within 120 s)"], False)
    err = done.stderr.replace(str(folder) + os.sep, "").replace(str(folder), ".")
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("fleetwatch: warning: ")]
    return Outcome(case, done.returncode, lines, "Traceback (most recent call last)" in err)


# --------------------------------------------------------------------------- table
def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render(outcomes: list[Outcome], version: str) -> str:
    """docs/errors.md: one table row per case, grouped."""
    clean = sum(o.clean for o in outcomes)
    bad = [o for o in outcomes if not o.clean]
    out = [
        "# Errors of the command line",
        "",
        "Every kind of bad input the command line covers, with the message it prints and its",
        "exit code. Generated by running each case (`python bench/cli_errors.py`, which writes",
        "this file); re-run it after changing a message. A clean case exits with code 2 and",
        "prints one line `fleetwatch: error: …` with no traceback. Paths are relative to the",
        "folder the command ran in.",
        "",
        "Other exit codes: 0 success; 1 a sweep with failed or crashed runs, or an internal",
        "error (a bug: one line `fleetwatch: internal error: …`; `FLEETWATCH_TRACEBACK=1`",
        "shows the traceback); 130 / 143 interrupted by Ctrl-C (SIGINT) / SIGTERM, one line",
        "`fleetwatch: interrupted`, no half-written output; 3 `fleetwatch run` with a strategy",
        "that broke an invariant of the simulation (one line per failed strategy; the run",
        'folder is written and marked `"status": "failed"`, docs/simulation.md).',
        "",
        f"fleetwatch {version}, {datetime.now(UTC):%Y-%m-%d}: **{len(outcomes)} kinds, {clean} clean**"
        + (f", {len(bad)} not clean (marked **bold** below)." if bad else "."),
        "",
    ]
    if bad:
        out += ["Not clean yet:", ""]
        out += [
            f"- {o.case.kind} (`{' '.join(o.case.argv[:2])}`): {o.status}"
            + (f" — pending: {o.case.pending}" if o.case.pending else "")
            for o in bad
        ]
        out.append("")
    group = None
    for i, o in enumerate(outcomes, start=1):
        if o.case.group != group:
            group = o.case.group
            out += ["", f"## {group}", "", "| # | Bad input | Command | Exit | Message | Status |"]
            out.append("|---|---|---|---|---|---|")
        message = o.lines[-1] if o.lines else "(nothing printed)"
        message = message.removeprefix("fleetwatch: error: ")
        status = o.status if o.clean else f"**{o.status}**"
        if o.case.pending:
            status += f" (pending: {o.case.pending})"
        command = "fleetwatch " + " ".join(o.case.argv)
        out.append(
            f"| {i} | {_cell(o.case.kind)} | `{_cell(command)}` | {o.code} | {_cell(message)} | {status} |"
        )
    return "\n".join(out) + "\n"


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main() -> int:
    """Run the cases; write the table; exit 1 if a case is not clean."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", metavar="TEXT", help="only cases whose group, kind or command contain TEXT")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "errors.md", help="table file")
    ap.add_argument("--no-write", action="store_true", help="print the table instead of writing it")
    ap.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    opts = ap.parse_args()
    todo = cases()
    if opts.only:
        t = opts.only.lower()
        todo = [c for c in todo if t in f"{c.group} {c.kind} {' '.join(c.argv)}".lower()]
    # SIGTERM ends like Ctrl-C, so the temporary case folders are removed.
    signal.signal(signal.SIGTERM, _raise_interrupt)
    version = _fleetwatch(["--version"], ROOT).stdout.split()[-1]
    with tempfile.TemporaryDirectory(prefix="fleetwatch-errors-") as tmp:
        root = Path(tmp)
        (root / "fixtures").mkdir()
        fixtures = build_fixtures(root / "fixtures")
        with ThreadPoolExecutor(max_workers=opts.jobs) as pool:
            outcomes = list(
                pool.map(lambda ic: run_case(ic[1], root / f"case{ic[0]:03d}", fixtures), enumerate(todo))
            )
    text = render(outcomes, version)
    if opts.no_write or opts.only:
        print(text)
    else:
        opts.out.write_text(text, encoding="utf-8")
        print(f"wrote {opts.out}", file=sys.stderr)
    bad = [o for o in outcomes if not o.clean]
    print(f"{len(outcomes)} cases, {len(outcomes) - len(bad)} clean", file=sys.stderr)
    for o in bad:
        print(f"  not clean: {o.case.kind}: {o.status}: {' | '.join(o.lines)[:300]}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

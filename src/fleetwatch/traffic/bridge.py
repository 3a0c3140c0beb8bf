"""A fleetwatch :class:`~fleetwatch.network.RoadNetwork` as a SUMO network, with the
segment ↔ SUMO edge mapping both ways.

Each undirected segment ``s`` becomes two SUMO edges, one per arc direction:
``s{s}f`` for arc ``2s`` (``seg_u → seg_v``) and ``s{s}b`` for arc ``2s + 1``. Nodes are
``n{i}`` (internal node index) at the network's own coordinates, so SUMO positions are
fleetwatch metres. The edges are written as plain XML (``.nod.xml``, ``.edg.xml``) with
the segment's official length and the lanes and speed of its street class
(:mod:`fleetwatch.traffic.streets`) and compiled by ``netconvert``. The compiled
``net.xml`` is read back to check that every arc has its edge.

For OpenStreetMap input, :func:`sumo_network_from_osm` lets ``netconvert --osm-files``
build the network from the ``.osm`` file itself (its own lanes, speeds and junctions)
and rebuilds the mapping by geometry: a SUMO edge belongs to the arc whose end nodes
are the nearest network nodes of its two junctions.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._sumo import TrafficError, run_tool
from fleetwatch.traffic.streets import street_profiles

__all__ = [
    "JUNCTION_TYPES",
    "SumoNetwork",
    "arc_edge_id",
    "sumo_network",
    "sumo_network_from_osm",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

JUNCTION_TYPES = ("priority", "traffic_light", "right_before_left")
"""Junction types the bridge can give the nodes (``netconvert`` node types)."""

NET_FILE = "network.net.xml"


def arc_edge_id(arc: int) -> str:
    """SUMO edge id of fleetwatch arc ``arc`` (``s{segment}f`` or ``s{segment}b``)."""
    return f"s{arc // 2}{'f' if arc % 2 == 0 else 'b'}"


@dataclass(frozen=True, eq=False)
class SumoNetwork:
    """A compiled SUMO network and its mapping to a fleetwatch network.

    Attributes
    ----------
    net_file
        The ``net.xml`` written by ``netconvert``.
    edge_ids
        SUMO edge ids (every edge of the network that carries cars).
    edge_arc
        The fleetwatch arc of each SUMO edge (``-1``: the edge matches no arc).
    edge_length_m, edge_speed_mps, edge_lanes
        Length, speed limit and lane count of each SUMO edge.
    n_arcs
        Number of arcs of the fleetwatch network (twice its segments).
    """

    net_file: Path
    edge_ids: tuple[str, ...]
    edge_arc: IntArray
    edge_length_m: FloatArray
    edge_speed_mps: FloatArray
    edge_lanes: IntArray
    n_arcs: int

    @property
    def n_segments(self) -> int:
        """Number of segments of the fleetwatch network."""
        return self.n_arcs // 2

    def edge_index(self) -> dict[str, int]:
        """SUMO edge id → row of :attr:`edge_ids`."""
        return self._edge_index

    @cached_property
    def _edge_index(self) -> dict[str, int]:
        return {e: k for k, e in enumerate(self.edge_ids)}

    @cached_property
    def _arc_rows(self) -> dict[int, list[int]]:
        rows: dict[int, list[int]] = {}
        for k, a in enumerate(self.edge_arc.tolist()):
            rows.setdefault(int(a), []).append(k)
        return rows

    def edges_of_arc(self, arc: int) -> list[str]:
        """SUMO edges that make up fleetwatch arc ``arc`` (one for a bridged network)."""
        return [self.edge_ids[k] for k in self._arc_rows.get(int(arc), [])]

    def edges_of_segment(self, segment: int) -> tuple[list[str], list[str]]:
        """SUMO edges of segment ``segment``: (``seg_u → seg_v``, ``seg_v → seg_u``)."""
        return self.edges_of_arc(2 * segment), self.edges_of_arc(2 * segment + 1)

    def arc_of_edge(self, edge_id: str) -> int:
        """Fleetwatch arc of SUMO edge ``edge_id`` (``-1`` if it matches none)."""
        k = self._edge_index.get(edge_id)
        if k is None:
            raise TrafficError(f"SUMO edge {edge_id!r} is not in {self.net_file}")
        return int(self.edge_arc[k])

    def segment_of_edge(self, edge_id: str) -> int:
        """Fleetwatch segment of SUMO edge ``edge_id`` (``-1`` if it matches none)."""
        a = self.arc_of_edge(edge_id)
        return a // 2 if a >= 0 else -1

    @property
    def arc_free_speed_mps(self) -> FloatArray:
        """Length-weighted speed limit of each arc (NaN for an arc without a SUMO edge)."""
        ok = self.edge_arc >= 0
        w = np.bincount(self.edge_arc[ok], self.edge_length_m[ok], minlength=self.n_arcs)
        ws = np.bincount(
            self.edge_arc[ok], self.edge_length_m[ok] * self.edge_speed_mps[ok], minlength=self.n_arcs
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(w > 0, ws / np.where(w > 0, w, 1.0), np.nan)

    @property
    def arc_length_m(self) -> FloatArray:
        """Total SUMO length of each arc (0 for an arc without a SUMO edge)."""
        ok = self.edge_arc >= 0
        out = np.bincount(self.edge_arc[ok], self.edge_length_m[ok], minlength=self.n_arcs)
        return np.asarray(out, dtype=np.float64)


@dataclass(frozen=True)
class _NetEdge:
    id: str
    from_node: str
    to_node: str
    length_m: float
    speed_mps: float
    lanes: int
    shape: tuple[tuple[float, float], tuple[float, float]] | None


def _read_net(net_file: Path) -> tuple[list[_NetEdge], dict[str, tuple[float, float]]]:
    edges: list[_NetEdge] = []
    junctions: dict[str, tuple[float, float]] = {}
    for _, el in ET.iterparse(net_file, events=("end",)):
        if el.tag == "edge" and el.get("function") is None:
            lanes = el.findall("lane")
            if lanes:
                shape_txt = lanes[0].get("shape", "")
                pts = [tuple(float(c) for c in p.split(",")[:2]) for p in shape_txt.split()]
                edges.append(
                    _NetEdge(
                        id=str(el.get("id")),
                        from_node=str(el.get("from")),
                        to_node=str(el.get("to")),
                        length_m=float(lanes[0].get("length", "0")),
                        speed_mps=float(lanes[0].get("speed", "0")),
                        lanes=len(lanes),
                        shape=(pts[0], pts[-1]) if len(pts) >= 2 else None,  # type: ignore[arg-type]
                    )
                )
            el.clear()
        elif el.tag == "junction":
            junctions[str(el.get("id"))] = (float(el.get("x", "nan")), float(el.get("y", "nan")))
            el.clear()
    return edges, junctions


def _write_plain(
    network: RoadNetwork, folder: Path, lanes: IntArray, speed_mps: FloatArray, junction_type: str
) -> tuple[Path, Path]:
    nodes = ET.Element("nodes")
    for i, (x, y) in enumerate(network.xy):
        ET.SubElement(nodes, "node", id=f"n{i}", x=f"{x:.3f}", y=f"{y:.3f}", type=junction_type)
    edges = ET.Element("edges")
    for s in range(network.n_segments):
        u, v = int(network.seg_u[s]), int(network.seg_v[s])
        common = {
            "numLanes": str(int(lanes[s])),
            "speed": f"{float(speed_mps[s]):.4f}",
            "length": f"{float(network.seg_length_m[s]):.3f}",
        }
        ET.SubElement(edges, "edge", id=arc_edge_id(2 * s), attrib={"from": f"n{u}", "to": f"n{v}", **common})
        ET.SubElement(
            edges, "edge", id=arc_edge_id(2 * s + 1), attrib={"from": f"n{v}", "to": f"n{u}", **common}
        )
    nod, edg = folder / "network.nod.xml", folder / "network.edg.xml"
    ET.ElementTree(nodes).write(nod, encoding="utf-8", xml_declaration=True)
    ET.ElementTree(edges).write(edg, encoding="utf-8", xml_declaration=True)
    return nod, edg


def _netconvert_common() -> list[str]:
    # Keep fleetwatch coordinates (no shift to the origin), keep every edge, and make
    # no turnarounds: a U-turn in the middle of a block is not a move Barcelona allows.
    return [
        "--offset.disable-normalization",
        "true",
        "--no-turnarounds",
        "true",
        "--no-warnings",
        "true",
    ]


def sumo_network(
    network: RoadNetwork,
    folder: str | Path,
    *,
    junction_type: str = "priority",
    lanes: Sequence[int] | None = None,
    speed_mps: Sequence[float] | None = None,
) -> SumoNetwork:
    """Compile ``network`` into a SUMO network in ``folder`` (plain XML + ``netconvert``).

    Parameters
    ----------
    network
        The fleetwatch road network.
    folder
        Output folder (created); receives ``network.nod.xml``, ``network.edg.xml`` and
        ``network.net.xml``.
    junction_type
        Node type of every junction, one of :data:`JUNCTION_TYPES`.
    lanes, speed_mps
        Lanes per direction and speed limit per segment; by default from the street
        class (:func:`fleetwatch.traffic.streets.street_profiles`).

    Returns
    -------
    SumoNetwork
        The compiled network; every arc has exactly one SUMO edge.

    Raises
    ------
    TrafficError
        ``netconvert`` fails, or the compiled network lacks an arc's edge.
    """
    if junction_type not in JUNCTION_TYPES:
        raise TrafficError(f"unknown junction type {junction_type!r}; use one of {', '.join(JUNCTION_TYPES)}")
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    lane_arr, speed_arr = street_profiles(network)
    if lanes is not None:
        lane_arr = np.asarray(lanes, dtype=np.int64)
    if speed_mps is not None:
        speed_arr = np.asarray(speed_mps, dtype=np.float64)
    if lane_arr.shape != (network.n_segments,) or speed_arr.shape != (network.n_segments,):
        raise TrafficError(f"give one lane count and one speed per segment ({network.n_segments})")
    if np.any(lane_arr < 1) or not np.all(speed_arr > 0):
        raise TrafficError("every segment needs at least one lane and a positive speed limit")
    nod, edg = _write_plain(network, d, lane_arr, speed_arr, junction_type)
    net_file = d / NET_FILE
    run_tool(
        "netconvert",
        [
            "--node-files",
            str(nod),
            "--edge-files",
            str(edg),
            "--output-file",
            str(net_file),
            *_netconvert_common(),
        ],
    )
    edges, _ = _read_net(net_file)
    by_id = {e.id: e for e in edges}
    ids = tuple(arc_edge_id(a) for a in range(network.n_arcs))
    missing = [e for e in ids if e not in by_id]
    if missing:
        raise TrafficError(f"netconvert dropped {len(missing)} edge(s), e.g. {missing[0]}; check the network")
    return SumoNetwork(
        net_file=net_file,
        edge_ids=ids,
        edge_arc=np.arange(network.n_arcs, dtype=np.int64),
        edge_length_m=np.array([by_id[e].length_m for e in ids]),
        edge_speed_mps=np.array([by_id[e].speed_mps for e in ids]),
        edge_lanes=np.array([by_id[e].lanes for e in ids], dtype=np.int64),
        n_arcs=network.n_arcs,
    )


def _match_arcs(
    network: RoadNetwork,
    edges: Sequence[_NetEdge],
    junctions: Mapping[str, tuple[float, float]],
    tolerance_m: float,
) -> IntArray:
    ids = sorted(junctions)
    pts = np.array([junctions[j] for j in ids], dtype=np.float64)
    near = network.nearest_nodes(pts)
    dist = np.hypot(*(network.xy[near] - pts).T)
    node_of = {j: int(n) for j, n, d in zip(ids, near, dist, strict=True) if d <= tolerance_m}
    leaving: dict[str, list[int]] = {}
    for k, e in enumerate(edges):
        leaving.setdefault(e.from_node, []).append(k)
    arcs = np.full(len(edges), -1, dtype=np.int64)
    for k, e in enumerate(edges):
        if e.from_node not in node_of:
            continue
        # Follow the street through junctions that the fleetwatch network simplified
        # away (osmnx drops nodes of degree two): each such junction has exactly one
        # way on that is not the way back.
        chain, prev, here = [k], e.from_node, e.to_node
        while here not in node_of and len(chain) <= len(edges):
            on = [c for c in leaving.get(here, []) if edges[c].to_node != prev]
            if len(on) != 1:
                break
            chain.append(on[0])
            prev, here = here, edges[on[0]].to_node
        if here not in node_of or node_of[here] == node_of[e.from_node]:
            continue
        arc = network.arcs_between([node_of[e.from_node]], [node_of[here]])[0]
        if arc >= 0:
            arcs[chain] = arc
    return arcs


def sumo_network_from_osm(
    osm_file: str | Path,
    network: RoadNetwork,
    folder: str | Path,
    *,
    tolerance_m: float = 15.0,
) -> SumoNetwork:
    """Build the SUMO network from an ``.osm`` file with ``netconvert --osm-files``.

    The mapping is rebuilt by geometry: each SUMO junction within ``tolerance_m`` of a
    network node is that node; a SUMO edge leaving such a junction is followed through
    unmatched junctions (nodes the network simplified away) to the next matched one,
    and the whole chain is given the arc between the two nodes. ``network`` must be the
    same ``.osm`` file loaded by :func:`fleetwatch.load_network` (projected to the same
    UTM zone as ``netconvert`` uses). Edges that match no arc (ways that fleetwatch
    dropped or split differently) get arc ``-1`` and are not recorded.

    Parameters
    ----------
    osm_file
        The OpenStreetMap XML file.
    network
        The fleetwatch network loaded from it.
    folder
        Output folder for ``network.net.xml``.
    tolerance_m
        Largest distance between a SUMO junction and its network node.

    Returns
    -------
    SumoNetwork
    """
    src = Path(osm_file)
    if not src.is_file():
        raise TrafficError(f"OSM file {src} not found; give the .osm file the network was loaded from")
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    net_file = d / NET_FILE
    run_tool(
        "netconvert",
        [
            "--osm-files",
            str(src),
            "--proj.utm",
            "true",
            "--output-file",
            str(net_file),
            "--keep-edges.by-vclass",
            "passenger",
            "--remove-edges.isolated",
            "true",
            *_netconvert_common(),
        ],
    )
    edges, junctions = _read_net(net_file)
    if not edges:
        raise TrafficError(f"netconvert built no car edge from {src}; is it a street map?")
    arcs = _match_arcs(network, edges, junctions, tolerance_m)
    return SumoNetwork(
        net_file=net_file,
        edge_ids=tuple(e.id for e in edges),
        edge_arc=arcs,
        edge_length_m=np.array([e.length_m for e in edges]),
        edge_speed_mps=np.array([e.speed_mps for e in edges]),
        edge_lanes=np.array([e.lanes for e in edges], dtype=np.int64),
        n_arcs=network.n_arcs,
    )

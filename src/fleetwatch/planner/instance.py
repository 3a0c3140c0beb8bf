"""Planning instances: one cluster's replanning problem (paper eq. 2–3), JSON round-trip.

A :class:`PlanningInstance` holds everything a planner needs and nothing else: the
network, the drones of the cluster as :class:`DroneTask` (planning origin ``O'_k``,
destination ``D_k``, arrival offset ``Δt_k`` and flight budget), the shared belief
(last-visit time per segment), the current time ``T_curr`` and the information model
(β, ω, R^max).

Budget convention
-----------------
``DroneTask.budget_s`` is the longest allowed *flight time from O'_k to D_k*. The
simulator computes it from the time the drone reaches ``O'_k`` (``T_curr + Δt_k``):
``min((1+α)·τ_s(O_k, D_k) − (T_curr + Δt_k − T_pickup,k), B_battery,k)``. The paper's
eq. (3) measures the elapsed time at ``T_curr`` and its constraint (2f) then allows
``t_D ≤ B_eff + Δt``, which would let each replan overrun the detour budget by
``Δt_k``; measuring at ``O'_k`` keeps every delivery inside ``(1+α)·τ_s``. In the model
the arrival bound is ``t_{D_k} ≤ Δt_k + budget_s`` with ``t_{O'_k} = Δt_k``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import PlanningError
from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork

__all__ = ["DroneTask", "PlanningInstance"]

FloatArray = npt.NDArray[np.float64]
FORMAT_VERSION = 1


@dataclass(frozen=True)
class DroneTask:
    """One drone of a cluster to plan.

    Attributes
    ----------
    drone_id
        The drone's identifier (informative).
    origin
        Planning origin ``O'_k`` (node index): the end node of the edge it is flying.
    destination
        Delivery destination ``D_k`` (node index).
    offset_s
        ``Δt_k``: time from ``T_curr`` until the drone reaches ``origin`` (s, ≥ 0).
    budget_s
        Longest allowed flight time from ``origin`` to ``destination`` (s).
    """

    drone_id: int
    origin: int
    destination: int
    offset_s: float
    budget_s: float


@dataclass(eq=False)
class PlanningInstance:
    """The joint replanning problem of one cluster.

    Attributes
    ----------
    network
        The road network (drones fly both arc directions of every segment).
    drones
        The cluster's drones; routes are returned in this order.
    last_visit
        Shared belief ``B``: last-visit time per segment (s, global clock). Values may
        lie in the future (visits other drones plan); they then give no reward.
    t_now_s
        ``T_curr``, the global time of the planning event (s).
    info
        β, ω and R^max per segment.
    speed_mps
        Constant flight speed; arc time ``τ_s(i, j) = ω_ij / speed``.
    """

    network: RoadNetwork
    drones: list[DroneTask]
    last_visit: FloatArray
    t_now_s: float
    info: InformationModel
    speed_mps: float = 8.0
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n_seg = self.network.n_segments
        self.last_visit = np.asarray(self.last_visit, dtype=np.float64)
        if self.last_visit.shape != (n_seg,):
            raise PlanningError(
                f"belief has shape {self.last_visit.shape} but the network has {n_seg} segments"
            )
        if self.info.n_segments != n_seg:
            raise PlanningError("information model and network disagree on the number of segments")
        if not self.speed_mps > 0:
            raise PlanningError(f"speed must be positive, got {self.speed_mps}")
        for d in self.drones:
            for node in (d.origin, d.destination):
                if not 0 <= node < self.network.n_nodes:
                    raise PlanningError(
                        f"drone {d.drone_id}: node {node} is not in the network "
                        f"(0..{self.network.n_nodes - 1})"
                    )
            if not (np.isfinite(d.offset_s) and d.offset_s >= 0):
                raise PlanningError(f"drone {d.drone_id}: offset_s must be finite and ≥ 0")
            if not np.isfinite(d.budget_s):
                raise PlanningError(f"drone {d.drone_id}: budget_s must be finite")

    def shortest_time_s(self, k: int) -> float:
        """Shortest flight time of drone ``k`` (index in :attr:`drones`)."""
        d = self.drones[k]
        return self.network.shortest_paths.dist_m(d.origin, d.destination) / self.speed_mps

    # ------------------------------------------------------------------ JSON
    def to_json_dict(self) -> dict[str, Any]:
        """Plain dictionary for JSON (see ``docs/planner.md`` for the format)."""
        net = self.network
        return {
            "format": "fleetwatch-planning-instance",
            "version": FORMAT_VERSION,
            "t_now_s": float(self.t_now_s),
            "speed_mps": float(self.speed_mps),
            "network": {
                "name": net.name,
                "crs": net.crs,
                "node_ids": [_py(v) for v in net.node_ids],
                "xy": np.round(net.xy, 4).tolist(),
                "segments": [
                    [int(u), int(v), float(w)]
                    for u, v, w in zip(net.seg_u, net.seg_v, net.seg_length_m, strict=True)
                ],
            },
            "segments": {
                "beta": self.info.beta.tolist(),
                "r_max": self.info.r_max.tolist(),
                "last_visit": self.last_visit.tolist(),
            },
            "drones": [
                {
                    "drone_id": d.drone_id,
                    "origin": d.origin,
                    "destination": d.destination,
                    "offset_s": d.offset_s,
                    "budget_s": d.budget_s,
                }
                for d in self.drones
            ],
            "meta": self.meta,
        }

    @classmethod
    def from_json_dict(cls, data: Any, *, where: str = "instance") -> PlanningInstance:
        """Inverse of :meth:`to_json_dict`; malformed data is a :class:`PlanningError`."""
        try:
            if not isinstance(data, dict) or data.get("format") != "fleetwatch-planning-instance":
                raise PlanningError(
                    f"{where}: not a fleetwatch planning instance (missing "
                    "'format': 'fleetwatch-planning-instance'); write one with "
                    "'fleetwatch plan --example FILE.json'"
                )
            version = data.get("version", FORMAT_VERSION)
            if version != FORMAT_VERSION:
                raise PlanningError(
                    f"{where}: instance format version {version!r} is not supported "
                    f"(this fleetwatch reads version {FORMAT_VERSION}); write it again "
                    "with this version"
                )
            n = data["network"]
            segs = _finite(n["segments"], "network.segments", where).reshape(-1, 3)
            xy = _finite(n["xy"], "network.xy", where).reshape(-1, 2)
            node_ids = np.asarray(n.get("node_ids", list(range(xy.shape[0]))))
            if node_ids.shape != (xy.shape[0],):
                raise PlanningError(f"{where}: network.node_ids needs one id per node ({xy.shape[0]})")
            net = RoadNetwork(
                xy=xy,
                seg_u=_indices(segs[:, 0], "network.segments (end node)", where),
                seg_v=_indices(segs[:, 1], "network.segments (end node)", where),
                seg_length_m=segs[:, 2].copy(),
                node_ids=node_ids,
                name=str(n.get("name", "instance")),
                crs=n.get("crs"),
            )
            _check_network(net, where)
            s = data["segments"]
            info = InformationModel(
                beta=_non_negative(s["beta"], "segments.beta", where),
                length_m=net.seg_length_m.astype(np.float64),
                r_max=_non_negative(s["r_max"], "segments.r_max", where),
            )
            drones = [
                DroneTask(
                    drone_id=int(_indices(d["drone_id"], "drones.drone_id", where, lo=None)),
                    origin=int(_indices(d["origin"], "drones.origin", where)),
                    destination=int(_indices(d["destination"], "drones.destination", where)),
                    offset_s=float(d.get("offset_s", 0.0)),
                    budget_s=float(d["budget_s"]),
                )
                for d in data["drones"]
            ]
            for arr, name in ((info.beta, "beta"), (info.r_max, "r_max")):
                if arr.shape != (net.n_segments,):
                    raise PlanningError(f"{where}: segments.{name} needs one value per segment")
            t_now = float(data["t_now_s"])
            if not np.isfinite(t_now):
                raise PlanningError(f"{where}: t_now_s must be a finite time (s)")
            speed = float(data.get("speed_mps", 8.0))
            if not (np.isfinite(speed) and speed > 0):
                raise PlanningError(f"{where}: speed_mps must be finite and positive, got {speed}")
            last = _finite(s["last_visit"], "segments.last_visit", where)
            if last.shape != (net.n_segments,):
                raise PlanningError(f"{where}: segments.last_visit needs one value per segment")
            return cls(
                network=net,
                drones=drones,
                last_visit=last,
                t_now_s=t_now,
                info=info,
                speed_mps=speed,
                meta=dict(data.get("meta", {})),
            )
        except PlanningError:
            raise
        except KeyError as exc:
            raise PlanningError(f"{where}: missing field {exc.args[0]!r}; see docs/planner.md") from None
        except (TypeError, ValueError, OverflowError, IndexError) as exc:
            raise PlanningError(f"{where}: malformed value ({exc}); see docs/planner.md") from None

    def save(self, path: str | Path) -> None:
        """Write the instance as JSON.

        Raises
        ------
        PlanningError
            The file cannot be written (e.g. its folder does not exist).
        """
        p = Path(path)
        if not p.parent.is_dir():
            raise PlanningError(f"cannot write {p}: folder {p.parent} does not exist; create it first")
        try:
            p.write_text(json.dumps(self.to_json_dict()), encoding="utf-8")
        except OSError as exc:
            raise PlanningError(f"cannot write {p} ({exc.strerror or exc}); choose another path") from None

    @classmethod
    def load(cls, path: str | Path) -> PlanningInstance:
        """Read an instance written by :meth:`save`.

        Raises
        ------
        PlanningError
            Missing file, invalid JSON or malformed content.
        """
        p = Path(path)
        if not p.is_file():
            raise PlanningError(
                f"instance file {p} not found; write one with 'fleetwatch plan --example {p}'"
            )
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise PlanningError(
                f"instance file {p} is not valid JSON ({exc.__class__.__name__}: {exc})"
            ) from None
        return cls.from_json_dict(data, where=str(p))


def _finite(values: Any, name: str, where: str) -> npt.NDArray[np.float64]:
    """``values`` as a float array with every entry finite (a null reads as NaN)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0 or not np.all(np.isfinite(arr)):
        raise PlanningError(f"{where}: {name} must be a list of finite numbers")
    return arr


def _non_negative(values: Any, name: str, where: str) -> npt.NDArray[np.float64]:
    """A finite, non-negative float array (β and R^max)."""
    arr = _finite(values, name, where)
    if np.any(arr < 0):
        raise PlanningError(f"{where}: {name} must not be negative")
    return arr


def _indices(values: Any, name: str, where: str, lo: int | None = 0) -> npt.NDArray[np.int64]:
    """Whole numbers (node indices or ids) as int64; fractions, NaN and huge values refused."""
    arr = np.asarray(values, dtype=np.float64)
    big = float(np.iinfo(np.int64).max)
    if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) >= big) or np.any(arr != np.round(arr)):
        raise PlanningError(f"{where}: {name} must be whole numbers")
    if lo is not None and np.any(arr < lo):
        raise PlanningError(f"{where}: {name} must be ≥ {lo}")
    return arr.astype(np.int64)


def _check_network(net: RoadNetwork, where: str) -> None:
    n = net.n_nodes
    if net.n_segments == 0:
        raise PlanningError(f"{where}: the network has no segments")
    if np.any(net.seg_u < 0) or np.any(net.seg_v >= n) or np.any(net.seg_v < 0) or np.any(net.seg_u >= n):
        raise PlanningError(f"{where}: a segment names a node outside 0..{n - 1}")
    if np.any(net.seg_u == net.seg_v):
        raise PlanningError(f"{where}: a segment is a self-loop")
    if not np.all(np.isfinite(net.seg_length_m)) or np.any(net.seg_length_m <= 0):
        raise PlanningError(f"{where}: segment lengths must be finite and positive")
    pairs = np.sort(np.stack([net.seg_u, net.seg_v], axis=1), axis=1)
    if np.unique(pairs, axis=0).shape[0] != pairs.shape[0]:
        raise PlanningError(f"{where}: two segments join the same two nodes; keep one")


def _py(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value

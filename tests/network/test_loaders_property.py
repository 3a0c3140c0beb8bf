"""Property tests: the network loaders never crash and never accept a broken network.

Random and mutated CSV pairs, GraphML and OpenStreetMap XML files (bytes deleted or
duplicated, fields emptied, NaN/negative lengths, unknown node ids, bad encodings)
must either load as a network that keeps every promise of the validator
(:func:`fleetwatch.network._validate.invariant_violations`) or raise a
``FleetwatchError`` with a one-line message. Any other exception is a bug.

The number of examples comes from the Hypothesis profile (``tests/conftest.py``):
``ci`` by default, ``HYPOTHESIS_PROFILE=soak`` for a long run.
"""

from __future__ import annotations

import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from fleetwatch._errors import FleetwatchError, FleetwatchWarning
from fleetwatch.network import load_network
from fleetwatch.network._validate import invariant_violations

# Field values that broke or could break a reader: empty, not numbers, non-finite,
# non-positive, overflowing, quotes, control characters, an undecodable byte (later).
_BAD_FIELDS = [
    "",
    " ",
    "nan",
    "NaN",
    "-1",
    "0",
    "-0.0",
    "inf",
    "-inf",
    "1e400",
    "abc",
    '"',
    "1_0",
    "\x00",
    "99999999999999999999",
]


def _mostly(draw: st.DrawFn, good: st.SearchStrategy[object], bad: st.SearchStrategy[object]) -> object:
    """A draw from ``good`` nine times in ten, else from ``bad`` (valid inputs must occur too)."""
    return draw(bad) if draw(st.integers(0, 9)) == 0 else draw(good)


@st.composite
def _csv_pair(draw: st.DrawFn) -> tuple[str, str]:
    """A small nodes/edges CSV pair (text), valid but for at most one drawn flaw."""
    n = draw(st.integers(2, 8))
    coords = st.floats(-1e4, 1e4, allow_nan=False)
    nodes = ["id,x,y,lat"] + [f"{i},{draw(coords)!r},{draw(coords)!r},{draw(coords)!r}" for i in range(n)]
    node = st.integers(0, n - 1)
    rows = [
        [draw(node), draw(node), draw(st.floats(0.1, 500.0)), draw(st.sampled_from(["a", "b", ""]))]
        for _ in range(draw(st.integers(1, 12)))
    ]
    flaw = draw(st.sampled_from(["none", "none", "none", "length", "unknown node"]))
    k = draw(st.integers(0, len(rows) - 1))
    if flaw == "length":
        rows[k][2] = draw(st.sampled_from([0.0, -5.0, float("nan"), float("inf")]))
    elif flaw == "unknown node":
        rows[k][draw(st.integers(0, 1))] = n
    edges = ["u,v,length_m,name"] + [f"{u},{v},{length!r},{name}" for u, v, length, name in rows]
    return "\n".join(nodes) + "\n", "\n".join(edges) + "\n"


def _field_mutation(text: str, draw: st.DrawFn) -> str:
    """Replace one CSV field (or XML attribute value) by a troublesome value."""
    lines = text.split("\n")
    k = draw(st.integers(0, max(0, len(lines) - 1)))
    fields = lines[k].split(",")
    j = draw(st.integers(0, max(0, len(fields) - 1)))
    fields[j] = draw(st.sampled_from(_BAD_FIELDS))
    lines[k] = ",".join(fields)
    return "\n".join(lines)


@st.composite
def _mutated(draw: st.DrawFn, text: str) -> bytes:
    """``text`` as UTF-8 bytes with up to three random mutations."""
    data = text
    if draw(st.booleans()):
        data = _field_mutation(data, draw)
    raw = bytearray(data.encode("utf-8"))
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["delete", "duplicate", "insert", "latin1"]))
        i = draw(st.integers(0, len(raw)))
        j = draw(st.integers(i, min(len(raw), i + 40)))
        if op == "delete":
            del raw[i:j]
        elif op == "duplicate":
            raw[i:i] = raw[i:j]
        elif op == "insert":
            raw[i:i] = draw(st.binary(min_size=1, max_size=6))
        else:  # a Latin-1 "é": not UTF-8
            raw[i:i] = b"\xe9"
    return bytes(raw)


def _check(load: Callable[[], object]) -> None:
    """Either a valid network or a one-line FleetwatchError; warnings only fleetwatch's, one line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            net = load()
        except FleetwatchError as exc:
            msg = str(exc)
            assert msg.strip() and "\n" not in msg, repr(msg)
            event(f"{type(exc).__name__}")
            net = None
    for w in caught:
        assert issubclass(w.category, FleetwatchWarning), (w.category, str(w.message))
        assert "\n" not in str(w.message)
    if net is not None:
        event("loaded")
        assert invariant_violations(net) == []  # type: ignore[arg-type]


@given(pair=_csv_pair(), data=st.data())
def test_csv_pairs_load_or_fail_cleanly(pair: tuple[str, str], data: st.DataObject) -> None:
    """Random and mutated CSV pairs: a valid network or a one-line FleetwatchError."""
    nodes, edges = pair
    which = data.draw(st.sampled_from(["nodes", "edges", "both", "neither", "neither"]))
    nodes_b = data.draw(_mutated(nodes)) if which in ("nodes", "both") else nodes.encode()
    edges_b = data.draw(_mutated(edges)) if which in ("edges", "both") else edges.encode()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "nodes.csv").write_bytes(nodes_b)
        (folder / "edges.csv").write_bytes(edges_b)
        _check(lambda: load_network(str(folder / "edges.csv")))


@st.composite
def _graphml(draw: st.DrawFn) -> str:
    """A small GraphML document written by hand (attribute types and values drawn)."""
    n = draw(st.integers(2, 6))
    crs = draw(st.sampled_from(["", "", "EPSG:25831", "EPSG:4326", "nonsense"]))
    ltype = draw(st.sampled_from(["double", "string", "long"]))
    out = [
        '<?xml version="1.0" encoding="utf-8"?>',
        '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">',
        '<key id="d0" for="node" attr.name="x" attr.type="double"/>',
        '<key id="d1" for="node" attr.name="y" attr.type="double"/>',
        f'<key id="d2" for="edge" attr.name="length" attr.type="{ltype}"/>',
        '<key id="d3" for="graph" attr.name="crs" attr.type="string"/>',
        f'<graph edgedefault="{draw(st.sampled_from(["undirected", "directed"]))}">',
    ]
    if crs:
        out.append(f'<data key="d3">{crs}</data>')
    # Degrees for a geographic crs (mostly in range), else metres.
    coord = st.floats(-100.0, 100.0) if crs == "EPSG:4326" else st.floats(-200.0, 5000.0, allow_nan=False)
    for i in range(n):
        x, y = draw(coord), draw(coord)
        out.append(f'<node id="n{i}"><data key="d0">{x!r}</data><data key="d1">{y!r}</data></node>')
    good = st.sampled_from(["12.5", "100", "250.75"])
    bad = st.sampled_from(["0", "-3", "nan", "", "x", "[1, 2]", "1e400"])
    for _ in range(draw(st.integers(0, 8))):
        u, v = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        body = f'<data key="d2">{_mostly(draw, good, bad)}</data>' if draw(st.integers(0, 4)) else ""
        out.append(f'<edge source="n{u}" target="n{v}">{body}</edge>')
    out += ["</graph>", "</graphml>"]
    return "\n".join(out) + "\n"


@given(doc=_graphml(), data=st.data())
def test_graphml_loads_or_fails_cleanly(doc: str, data: st.DataObject) -> None:
    """Random and mutated GraphML: a valid network or a one-line FleetwatchError."""
    raw = data.draw(_mutated(doc)) if data.draw(st.integers(0, 2)) == 0 else doc.encode()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "g.graphml"
        path.write_bytes(raw)
        _check(lambda: load_network(str(path)))


@st.composite
def _osm_xml(draw: st.DrawFn) -> str:
    """A small OpenStreetMap XML document: nodes near Barcelona and tagged ways."""
    n = draw(st.integers(1, 6))
    out = ['<?xml version="1.0" encoding="UTF-8"?>', '<osm version="0.6" generator="test">']
    for i in range(n):
        lat = 41.39 + draw(st.integers(0, 20)) * 1e-4
        lon = 2.17 + draw(st.integers(0, 20)) * 1e-4
        out.append(f'  <node id="{i + 1}" lat="{lat:.5f}" lon="{lon:.5f}"/>')
    tag = st.sampled_from(
        [("highway", "residential"), ("highway", "primary"), ("building", "yes"), ("waterway", "river")]
    )
    for w in range(draw(st.integers(0, 4))):
        refs = draw(st.lists(st.integers(1, n + 1), min_size=2, max_size=5))  # n + 1 is unknown
        k, v = draw(tag)
        nds = "".join(f'<nd ref="{r}"/>' for r in refs)
        out.append(f'  <way id="{w + 100}">{nds}<tag k="{k}" v="{v}"/></way>')
    out.append("</osm>")
    return "\n".join(out) + "\n"


@settings(max_examples=min(settings().max_examples, 300))
@given(doc=_osm_xml(), data=st.data())
def test_osm_xml_loads_or_fails_cleanly(doc: str, data: st.DataObject) -> None:
    """Random and mutated .osm files: a valid network or a one-line FleetwatchError."""
    pytest.importorskip("osmnx")
    raw = data.draw(_mutated(doc)) if data.draw(st.booleans()) else doc.encode()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.osm"
        path.write_bytes(raw)
        _check(lambda: load_network(str(path)))

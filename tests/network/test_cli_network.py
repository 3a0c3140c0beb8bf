"""Tests of ``fleetwatch network info|plot``: output, bad input on the command line, figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fleetwatch.cli import main
from fleetwatch.network import load_network
from tests.conftest import BARCELONA

DATA = Path(__file__).resolve().parents[1] / "data"
NODES = "id,x,y\n1,0,0\n2,100,0\n3,100,100\n"


def _pair(tmp_path: Path, nodes: str | None, edges: str | None) -> Path:
    """Write nodes.csv/edges.csv (``None``: leave the file out); return the edges path."""
    if nodes is not None:
        (tmp_path / "nodes.csv").write_text(nodes, encoding="utf-8")
    if edges is not None:
        (tmp_path / "edges.csv").write_text(edges, encoding="utf-8")
    return tmp_path / "edges.csv"


def _info_json(capsys: pytest.CaptureFixture[str], spec: str) -> dict[str, object]:
    assert main(["network", "info", "--network", spec, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run the CLI, expect exit 2 and exactly one stderr line without a traceback."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("fleetwatch: error: ")
    assert "Traceback" not in captured.err
    return lines[0]


# ---------------------------------------------------------------------- bad input
BAD_INPUT = {
    "missing file": (None, None, "edges.csv not found"),
    "missing nodes file": (None, "u,v,length_m\n1,2,100\n", "nodes file"),
    "empty file": (NODES, "", "is empty; it needs a header line (u,v,length_m)"),
    "missing column": (NODES, "u,v,len_km\n1,2,0.1\n", "has no column 'length_m'"),
    "non-numeric length": (
        NODES,
        "u,v,length_m\n1,2,100\n2,3,far\n",
        "line 3: length_m 'far' is not a number",
    ),
    "non-positive length": (
        NODES,
        "u,v,length_m\n1,2,-1\n",
        "line 2: length_m -1 must be finite and positive",
    ),
    "zero length": (
        NODES,
        "u,v,length_m\n1,2,100\n2,3,0\n",
        "line 3: length_m 0 must be finite and positive",
    ),
    "unknown node": (NODES, "u,v,length_m\n1,2,100\n3,4,100\n", "line 3: edge names unknown node '4'"),
    "self-loop only": (NODES, "u,v,length_m\n1,1,10\n3,3,10\n", "every edge is a self-loop"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_bad_network_files(tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str) -> None:
    """Each bad-input case: exit 2, one stderr line naming the problem, no traceback."""
    nodes, edges, expected = BAD_INPUT[case]
    spec = _pair(tmp_path, nodes, edges)
    line = _one_line_error(capsys, ["network", "info", "--network", str(spec)])
    assert expected in line
    assert str(tmp_path) in line or "self-loop" in line  # names the file


def test_unknown_spec(capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown --network spec lists the accepted forms."""
    line = _one_line_error(capsys, ["network", "info", "--network", "gotham"])
    assert "unknown network spec 'gotham'" in line
    assert "place:QUERY" in line and ".graphml" in line


def test_place_offline(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """place: without a connection fails in one line that suggests the offline file options."""
    ox = pytest.importorskip("osmnx")
    import requests

    def offline(*args: object, **kwargs: object) -> None:
        raise requests.exceptions.ConnectionError("HTTPSConnectionPool: Failed to resolve 'nominatim'")

    monkeypatch.setattr(ox, "graph_from_place", offline)
    monkeypatch.setenv("FLEETWATCH_CACHE", str(tmp_path))
    line = _one_line_error(capsys, ["network", "info", "--network", "place:Eixample, Barcelona, Spain"])
    assert "cannot download place:Eixample, Barcelona, Spain" in line
    assert "--network path/to/edges.csv" in line and ".graphml" in line and ".osm" in line


def test_osm_without_extra(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """A .osm file without osmnx installed: exit 2 with the pip command of the extra."""
    import sys

    monkeypatch.setitem(sys.modules, "osmnx", None)
    line = _one_line_error(capsys, ["network", "info", "--network", str(DATA / "tiny.osm")])
    assert "pip install 'fleetwatch[osm]'" in line


def test_disconnected_graph_warns_and_keeps_largest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A disconnected graph: exit 0, one warning line on stderr, the largest component reported."""
    spec = _pair(tmp_path, NODES + "7,500,500\n8,600,500\n", "u,v,length_m\n1,2,100\n2,3,100\n7,8,100\n")
    assert main(["network", "info", "--network", str(spec), "--json"]) == 0
    captured = capsys.readouterr()
    warn = captured.err.strip().splitlines()
    assert len(warn) == 1 and warn[0].startswith("fleetwatch: warning: ")
    assert "kept the largest (3 of 5 nodes)" in warn[0]
    info = json.loads(captured.out)
    assert (info["nodes"], info["segments"], info["components"]) == (3, 2, 1)


def test_bad_plot_suffix(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """``network plot --out x.svg`` is a one-line error naming the accepted types."""
    line = _one_line_error(capsys, ["network", "plot", "--out", str(tmp_path / "x.svg")])
    assert ".png or .pdf" in line
    assert not (tmp_path / "x.svg").exists()


def test_bad_beta_source(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """An unknown --beta source is a one-line error listing the sources."""
    argv = [
        "network",
        "plot",
        "--network",
        str(DATA / "tiny_edges.csv"),
        "--beta",
        "magic",
        "--out",
        str(tmp_path / "x.png"),
    ]
    assert "unknown β source 'magic'" in _one_line_error(capsys, argv)


# ---------------------------------------------------------------------- info output
def test_info_default_network_in_issue_bands(capsys: pytest.CaptureFixture[str]) -> None:
    """``network info --json`` on the built-in network: figures inside the expected bands."""
    info = _info_json(capsys, "eixample")
    assert 805 * 0.95 <= info["nodes"] <= 805 * 1.05  # type: ignore[operator]
    assert 1397 * 0.95 <= info["segments"] <= 1397 * 1.05  # type: ignore[operator]
    assert 7.1 <= info["area_km2"] <= 8.1  # type: ignore[operator]
    assert 6.6 <= info["mean_degree_in_out"] <= 7.2  # type: ignore[operator]
    assert info["components"] == 1
    assert info["shortest_paths"] == "all-pairs"
    assert info["crs"] == "EPSG:25831"


def test_info_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    """The text form of ``network info`` shows every figure with its unit."""
    assert main(["network", "info", "--network", str(DATA / "tiny_edges.csv")]) == 0
    out = capsys.readouterr().out
    for needle in (
        "network          tiny",
        "nodes            6",
        "segments         7",
        "total length     0.7 km",
        "area             0.02 km²",
        "mean degree      4.67",
        "components       1",
        "shortest paths (all-pairs)",
    ):
        assert needle in out, out


@pytest.mark.parametrize(("stem", "nodes", "segments"), [("eixample", 641, 1119), ("city", 9030, 14296)])
def test_info_real_barcelona(
    capsys: pytest.CaptureFixture[str], stem: str, nodes: int, segments: int
) -> None:
    """The real Barcelona files give the README's node and segment counts."""
    edges = BARCELONA / f"{stem}_edges.csv"
    if not edges.is_file():
        pytest.skip("real Barcelona data not present")
    info = _info_json(capsys, str(edges))
    assert (info["nodes"], info["segments"], info["components"]) == (nodes, segments, 1)
    assert info["shortest_paths"] == ("all-pairs" if nodes <= 3000 else "rows on demand")
    if stem == "eixample":
        assert info["total_length_km"] == pytest.approx(129.2, abs=0.05)  # README: 129.2 km


# ---------------------------------------------------------------------- plot
def test_plot_structure(tmp_path: Path) -> None:
    """plot_network draws one line per segment coloured by β, with a colour bar."""
    from matplotlib.collections import LineCollection

    from fleetwatch.information import beta_from_spec
    from fleetwatch.viz.network import plot_network

    net = load_network(str(DATA / "tiny_edges.csv"))
    beta = beta_from_spec(net, "street_class")
    fig = plot_network(net, beta)
    ax = fig.axes[0]
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(lines) == 1
    assert len(lines[0].get_segments()) == net.n_segments
    np.testing.assert_array_equal(lines[0].get_array(), beta)
    # The map convention of every figure: metres from the south-west corner.
    corner = net.xy.min(axis=0)
    np.testing.assert_allclose(lines[0].get_segments()[0], net.xy[[net.seg_u[0], net.seg_v[0]]] - corner)
    assert lines[0].colorbar is not None
    assert "per m per s" in lines[0].colorbar.ax.get_ylabel()
    assert ax.get_aspect() == 1.0
    assert "m from the south-west corner" in ax.get_xlabel()


def test_plot_cli_png_is_not_blank(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``network plot --out x.png`` writes a PNG with drawn (non-white, varied) pixels."""
    from matplotlib.image import imread

    out = tmp_path / "net.png"
    argv = ["network", "plot", "--network", str(DATA / "tiny_edges.csv"), "--out", str(out)]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    img = imread(out)
    rgb = img[..., :3]
    non_white = np.mean(np.any(rgb < 0.9, axis=-1))
    assert 0.01 < non_white < 0.9  # lines, labels and colour bar, not an empty canvas
    assert np.unique(rgb.reshape(-1, 3), axis=0).shape[0] > 20  # a colour scale was drawn


def test_plot_cli_pdf(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--out x.pdf`` writes a PDF (by suffix), with a random β field from a seed."""
    out = tmp_path / "net.pdf"
    argv = [
        "network",
        "plot",
        "--network",
        str(DATA / "tiny_edges.csv"),
        "--beta",
        "random",
        "--seed",
        "3",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    assert out.read_bytes()[:5] == b"%PDF-"


def test_plot_rejects_wrong_beta_length() -> None:
    """plot_network refuses a β array of the wrong length."""
    from fleetwatch._errors import ConfigError
    from fleetwatch.viz.network import plot_network

    net = load_network(str(DATA / "tiny_edges.csv"))
    with pytest.raises(ConfigError, match="β has 2 values but the network has 7 segments"):
        plot_network(net, [1.0, 2.0])


# ---------------------------------------------------------------------- help
@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["network", "--help"], ["info", "plot", "fleetwatch network info --json"]),
        (
            ["network", "info", "--help"],
            ["convex hull", "--network SPEC", "place:QUERY", "fleetwatch network info --network"],
        ),
        (
            ["network", "plot", "--help"],
            ["coloured by their uncertainty", "--beta SOURCE", "fleetwatch network plot --out", "csv:PATH"],
        ),
    ],
)
def test_help_is_useful(capsys: pytest.CaptureFixture[str], argv: list[str], needles: list[str]) -> None:
    """Every ``--help`` has a description, the options and an example."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    out = capsys.readouterr().out
    for needle in needles:
        assert needle in out, out


def test_network_without_action_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    """``fleetwatch network`` alone prints its help and exits 0."""
    assert main(["network"]) == 0
    assert "ACTION" in capsys.readouterr().out

"""``fleetwatch network info|plot``: inspect and draw a road network."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
import time
from typing import Any

from fleetwatch.commands._options import DEFAULT_NETWORK, NETWORK_HELP, add_network_option

__all__ = ["DEFAULT_NETWORK", "NETWORK_HELP", "add_network_option", "register"]

_INFO_EPILOG = """\
examples:
  fleetwatch network info
  fleetwatch network info --network eixample --json
  fleetwatch network info --network barcelona-city
  fleetwatch network info --network data/eixample_edges.csv
  fleetwatch network info --network city.graphml
  fleetwatch network info --network 'place:Eixample, Barcelona, Spain'

The time reported includes preparing the shortest paths the planner needs
(all-pairs matrices up to 3,000 nodes, else one on-demand row).
See docs/networks.md for the file formats.
"""

_PLOT_EPILOG = """\
examples:
  fleetwatch network plot --out barcelona-eixample.png
  fleetwatch network plot --network eixample --beta street_class --out synthetic.pdf
  fleetwatch network plot --beta random --seed 7 --out random-beta.png

β sources: uniform (same β everywhere), street_class (by street type/highway
class), random (seeded smooth random field), csv:PATH (segment,beta or u,v,beta).
"""


def register(subparsers: Any) -> None:
    """Add ``network`` with its ``info`` and ``plot`` actions to the CLI."""
    net = subparsers.add_parser(
        "network",
        help="inspect or draw a road network",
        description="Inspect (info) or draw (plot) a road network from any supported source.",
        epilog="examples:\n  fleetwatch network info --json\n  fleetwatch network plot --out net.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    net.set_defaults(func=lambda args: _print_help(net))
    actions = net.add_subparsers(dest="network_command", metavar="ACTION")

    info = actions.add_parser(
        "info",
        help="print size figures of a road network",
        description=_wrap(
            "Load a road network and print its name, nodes, segments, total length (km), "
            "area (km², convex hull of the nodes), mean in+out degree, number of connected "
            "components, segment lengths and the load + shortest-path preparation time."
        ),
        epilog=_INFO_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_network_option(info)
    info.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    info.set_defaults(func=run_info)

    plot = actions.add_parser(
        "plot",
        help="draw a road network coloured by β",
        description=_wrap(
            "Draw a road network's segments coloured by their uncertainty growth density β "
            "(information units per metre per second), with a colour bar; axes in metres "
            "from the network's south-west corner. "
            "The output type follows the file name: .png or .pdf."
        ),
        epilog=_PLOT_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_network_option(plot)
    plot.add_argument(
        "--beta",
        metavar="SOURCE",
        default="street_class",
        help="β source: uniform, street_class (default), random or csv:PATH",
    )
    plot.add_argument(
        "--seed", type=int, default=0, help="seed of the random β field (--beta random); default 0"
    )
    plot.add_argument(
        "--out", metavar="FILE", default="network.png", help="output .png or .pdf (default network.png)"
    )
    plot.set_defaults(func=run_plot)


def _wrap(text: str) -> str:
    # The raw formatter keeps the epilog's layout; wrap the descriptions ourselves.
    return textwrap.fill(text, width=78)


def _print_help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 0


def network_info(spec: str) -> dict[str, Any]:
    """Load ``spec``, prepare shortest paths and return the figures ``info`` prints.

    Parameters
    ----------
    spec
        A network spec (see :func:`fleetwatch.network.load_network`).

    Returns
    -------
    dict
        :meth:`RoadNetwork.summary` fields plus ``spec``, ``about`` (real or synthetic
        for a built-in network, else the kind of source), ``crs``, ``load_s``,
        ``shortest_paths_s``, ``shortest_paths`` (``all-pairs`` or ``rows on demand``)
        and ``total_s``.
    """
    from fleetwatch.network import BUILTIN_NETWORKS, load_network

    t0 = time.perf_counter()
    network = load_network(spec)
    t1 = time.perf_counter()
    sp = network.shortest_paths
    # Large networks compute rows on demand; time one, as the planner's first query would.
    sp.row_m(0)
    t2 = time.perf_counter()
    out = network.summary().as_dict()
    out.update(
        spec=spec,
        about=BUILTIN_NETWORKS.get(spec.strip().lower() or "barcelona-eixample", "loaded from " + spec),
        crs=network.crs,
        shortest_paths="all-pairs" if sp.dense else "rows on demand",
        load_s=round(t1 - t0, 4),
        shortest_paths_s=round(t2 - t1, 4),
        total_s=round(t2 - t0, 4),
    )
    return out


def run_info(args: argparse.Namespace) -> int:
    """Run ``fleetwatch network info``."""
    info = network_info(args.network)
    if args.json:
        print(json.dumps(info, indent=2, ensure_ascii=False))
        return 0
    lines = [
        f"network          {info['name']}",
        f"about            {info['about']}",
        f"crs              {info['crs'] or 'unknown (planar metres)'}",
        f"nodes            {info['nodes']:,}",
        f"segments         {info['segments']:,}",
        f"total length     {info['total_length_km']:.1f} km",
        f"area             {info['area_km2']:.2f} km² (convex hull of the nodes)",
        f"mean degree      {info['mean_degree_in_out']:.2f} (in+out arcs per node)",
        f"components       {info['components']}",
        "segment length   "
        f"{info['segment_length_min_m']:.1f} / {info['segment_length_median_m']:.1f} / "
        f"{info['segment_length_max_m']:.1f} m (min / median / max)",
        f"loaded in        {info['load_s']:.2f} s; shortest paths ({info['shortest_paths']}) "
        f"{info['shortest_paths_s']:.2f} s",
    ]
    print("\n".join(lines))
    return 0


def run_plot(args: argparse.Namespace) -> int:
    """Run ``fleetwatch network plot``."""
    from pathlib import Path

    from fleetwatch._errors import ConfigError
    from fleetwatch.information import beta_from_spec
    from fleetwatch.network import load_network
    from fleetwatch.viz.network import FIGURE_SUFFIXES, plot_network

    out = Path(args.out)
    # Check the output name before the (possibly slow) load.
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise ConfigError(f"cannot write a figure to {out}: use a .png or .pdf file name")
    network = load_network(args.network)
    beta = beta_from_spec(network, args.beta, seed=args.seed)
    plot_network(network, beta, out=out)
    print(f"wrote {out} ({network.n_segments:,} segments, β from {args.beta})", file=sys.stdout)
    return 0

"""Colours of every figure, the animation and the replay page.

All colours come from the Okabe–Ito palette (Okabe & Ito, *Color Universal Design*,
2008), which stays distinguishable under the common colour-vision deficiencies. The
paper's conventions are kept where it has them: parcel origins green, destinations
blue; trajectories blue while delivering, purple on the way to a pickup, orange on the
way to a charger.
"""

from __future__ import annotations

__all__ = [
    "AGE_CMAP",
    "COVERAGE_CMAP",
    "DESTINATION",
    "HIGHLIGHT",
    "LEG_COLORS",
    "NETWORK",
    "OKABE_ITO",
    "ORIGIN",
    "STATION",
    "STRATEGY_COLORS",
    "strategy_color",
]

OKABE_ITO: dict[str, str] = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}
"""The eight Okabe–Ito colours."""

LEG_COLORS: dict[str, str] = {
    "deliver": OKABE_ITO["blue"],
    "pickup": OKABE_ITO["reddish_purple"],
    "charge": OKABE_ITO["orange"],
    "charging": OKABE_ITO["orange"],
    "idle": "#7F7F7F",
}
"""Trajectory / drone colour by leg or state (``charging``: at a station, ``idle``: waiting)."""

STRATEGY_COLORS: dict[str, str] = {
    "shortest": OKABE_ITO["black"],
    "distributed": OKABE_ITO["sky_blue"],
    "decentralized": OKABE_ITO["vermillion"],
    "centralized": OKABE_ITO["bluish_green"],
}
"""Line / bar colour per strategy (the proposed method in vermillion)."""

ORIGIN = OKABE_ITO["bluish_green"]
"""Parcel origins (paper: green)."""
DESTINATION = OKABE_ITO["sky_blue"]
"""Parcel destinations (paper: blue; sky blue keeps them apart from delivering legs)."""
STATION = OKABE_ITO["black"]
"""Charging stations."""
HIGHLIGHT = OKABE_ITO["vermillion"]
"""Merging/replanning clusters and the replanning plane (paper: red)."""
NETWORK = "#BFBFBF"
"""Road segments in the background."""
AGE_CMAP = "cividis"
"""Colour map of age of information (perceptually uniform, colour-blind safe)."""
COVERAGE_CMAP = "viridis"
"""Colour map of visit counts."""

_EXTRA = [OKABE_ITO[k] for k in ("orange", "blue", "yellow", "reddish_purple")]


def strategy_color(name: str, index: int = 0) -> str:
    """Return the colour of strategy ``name``; unknown names cycle through spare colours.

    Parameters
    ----------
    name
        Strategy name, e.g. ``"decentralized"``.
    index
        Position of the strategy in its run, used for names outside the paper's four.

    Returns
    -------
    str
        A hex colour.
    """
    return STRATEGY_COLORS.get(name, _EXTRA[index % len(_EXTRA)])

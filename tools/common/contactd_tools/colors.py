"""One colour per segment, the same in every picture contactd's tools make
(contactd-view, the plots, the MCAP and the Rerun recording): segments take
the colours below in the configuration's sensor order (model.sensors);
links outside every segment are grey. The palette is Okabe and Ito's,
told apart by people with the common colour-vision deficiencies."""

PALETTE = ["#0072b2", "#e69f00", "#009e73", "#cc79a7", "#56b4e9", "#d55e00", "#f0e442"]
NO_SEGMENT = "#8c8c8c"
# Links wear a pale tint of their segment's colour, so that a contact
# marker (full colour) always stands out from the link it is on.
TINT_TOWARDS, TINT = (0xe6, 0xe6, 0xe6), 0.62


def segment_colors(names):
    """{segment: "#rrggbb"} for the segment names in configuration order."""
    return {n: PALETTE[i % len(PALETTE)] for i, n in enumerate(names)}


def rgb(hexstr):
    """(r, g, b) in 0..1."""
    h = hexstr.lstrip("#")
    return tuple(int(h[i:i + 2], 16) / 255 for i in (0, 2, 4))


def rgb255(hexstr):
    h = hexstr.lstrip("#")
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))


def tint(hexstr):
    """The pale tint of a segment's colour that its links wear."""
    return "#" + "".join("%02x" % round(v + (t - v) * TINT) for v, t in zip(rgb255(hexstr), TINT_TOWARDS))

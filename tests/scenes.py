"""Small scenes shared by the tests."""


def dam_over_bump(out, **over):
    """A 20 x 20 cm column released over a 4 cm bump in an 80 cm tank (dx = 2 cm): migration,
    rebalancing and free-surface motion in a few hundred steps. ``over``: top-level case keys."""
    case = {
        "name": "dam_over_bump",
        "domain": {"x_min": 0.0, "x_max": 0.8, "z_top": 0.4},
        "resolution": {"dx": 0.02},
        "transform": {"kind": "bottom_fitted",
                      "bottom": {"kind": "piecewise_linear", "smooth_width": 0.06,
                                 "points": [[0.3, 0.0], [0.45, 0.04], [0.6, 0.0]]}},
        "fluid": [{"x": [0.0, 0.2], "level": 0.2}],
        "stabilisation": {"gamma": 0.01, "ops": {"enabled": True}, "ds": {"enabled": True},
                          "xsph": {"enabled": True}},
        "time": {"end": 1.0},
        "output": {"directory": str(out)},
        "parallel": {"rebalance_every": 20, "max_imbalance": 0.05},
    }
    case.update(over)
    return case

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


def current_over_sigma_bump(out, **over):
    """A 0.6 m/s current in a 1.2 m tank, 20 cm deep, over a 13 cm bump on sigma particles
    (10 rows in every column, alpha 1 to 2.9): particles split as they climb the bump
    (V_hat > 1.5 dx^2) and merge as they leave it (refinement, issue 19). ``over``: top-level
    case keys."""
    case = {
        "name": "current_over_sigma_bump",
        "domain": {"x_min": 0.0, "x_max": 1.2, "z_top": 0.4, "wall_source": "impermeable"},
        "resolution": {"dx": 0.02},
        "transform": {"kind": "sigma", "eta0": 0.2, "H_hat": 0.2, "D_min": 0.05,
                      "bottom": {"kind": "piecewise_linear", "smooth_width": 0.05,
                                 "points": [[0.3, 0.0], [0.6, 0.13], [0.9, 0.0]]}},
        "fluid": [{"x": [0.0, 1.2], "level": 0.2, "velocity": [0.6, 0.0]}],
        "free_surface": {"pressure": "half_cell"},
        "stabilisation": {"gamma": 0.0, "ops": {"enabled": True}, "ds": {"enabled": True},
                          "xsph": {"enabled": True}},
        "refinement": {"enabled": True, "split_above": 1.5, "merge_below": 0.6},
        "time": {"end": 0.3, "dt_max": 1.0e-3},
        "output": {"directory": str(out), "interval": 0.1,
                   "fields": ["position", "velocity", "pressure", "kind", "id", "volume"]},
    }
    case.update(over)
    return case

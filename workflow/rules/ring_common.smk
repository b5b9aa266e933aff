# Settings of the ring figures (Figs. 3a-b): defaults and the parameters of their jobs.
# Kept apart from ring.smk, which holds the rules only.

RING_FIG = config.get("ring_figures", {}) or {}

RING_FIG_DEFAULTS = {
    "v": 0.7,
    "r": {"start": 0.02, "stop": 1.30, "step": 0.02},
    "extra_r": [1.305, 1.31, 1.315, 1.318],
    "N": None,
    "insets": [
        {"init": "prolate", "r": 0.05},
        {"init": "prolate", "r": 0.42},
        {"init": "prolate", "r": 0.9},
        {"init": "prolate", "r": 1.16},
        {"init": "oblate", "r": 0.7},
        {"init": "oblate", "r": 1.22},
        {"init": "oblate", "r": 1.3},
    ],
    "energy_ylim": [1.5, 4.6],
    "force_ylim": [-10.0, 12.0],
    "dpi": None,
}


def ring_fig_setting(key):
    value = RING_FIG.get(key)
    return RING_FIG_DEFAULTS[key] if value is None else value


def ring_fig_data_params():
    """What the branches depend on (the drawing settings are left out)."""
    n = ring_fig_setting("N")
    return {
        "v": float(ring_fig_setting("v")),
        "r": ring_fig_setting("r"),
        "extra_r": [float(x) for x in ring_fig_setting("extra_r")],
        "n": int(config["N"] if n is None else n),
        "tol": float(config["tol"]),
        "max_wall_per_point": float(config["max_wall_per_point"]),
    }


def ring_fig_draw_params():
    dpi = ring_fig_setting("dpi")
    return {
        "insets": [dict(x) for x in ring_fig_setting("insets")],
        "energy_ylim": ring_fig_setting("energy_ylim"),
        "force_ylim": ring_fig_setting("force_ylim"),
        "dpi": int(config["figures"]["dpi"] if dpi is None else dpi),
    }


def ring_fig_full_params():
    """What the whole branches of Fig. 3a depend on: v, N, tol and the wall budget of one
    branch (the continuation budget of the located boundaries)."""
    data = ring_fig_data_params()
    return {
        "v": data["v"],
        "n": data["n"],
        "tol": data["tol"],
        "max_wall": float(boundary_setting("ring", "max_wall")),
    }

# Settings of the ring figures (Figs. 3a-b): the parameters of their jobs, from
# config["ring_figures"] (defaults: workflow/schemas/config.schema.yaml). Kept apart from
# ring.smk, which holds the rules only.

RING_FIG = config["ring_figures"]


def ring_fig_data_params():
    """What the branches depend on (the drawing settings are left out)."""
    return {
        "v": float(RING_FIG["v"]),
        "r": RING_FIG["r"],
        "extra_r": [float(x) for x in RING_FIG["extra_r"]],
        "n": int(setting(RING_FIG["N"], config["N"])),
        "tol": float(config["tol"]),
        "max_wall_per_point": float(config["max_wall_per_point"]),
    }


def ring_fig_draw_params():
    return {
        "insets": [dict(x) for x in RING_FIG["insets"]],
        "energy_ylim": RING_FIG["energy_ylim"],
        "force_ylim": RING_FIG["force_ylim"],
        "dpi": int(setting(RING_FIG["dpi"], config["figures"]["dpi"])),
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

"""Figures of a results.h5 file: strain and curvature along the members, deformed shape, energies."""

from pathlib import Path

import numpy as np

from ancf.io.results import FORMAT

MAX_CURVES = 8


def _instants(n: int) -> list[int]:
    """At most MAX_CURVES output instants, evenly spread, the last one included."""
    return sorted({int(round(x)) for x in np.linspace(0, n - 1, min(n, MAX_CURVES))})


def _label(f, i: int) -> str:
    t = f["time"][i]
    return f"load factor {t:g}" if f.attrs["analysis"] == "static" else f"t = {t:g} s"


def write_figures(results_file: Path, out: Path, scale: float = 1.0) -> list[Path]:
    """Write strain.png, shape.png and (dynamic, two or more instants) energy.png to out; return the paths."""
    import h5py
    import matplotlib.pyplot as plt

    try:
        f = h5py.File(results_file, "r")
    except OSError as err:
        raise ValueError(f"{results_file}: cannot open as HDF5 ({err})") from None
    with f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{results_file}: not a results file written by 'ancf run'")
        out.mkdir(parents=True, exist_ok=True)
        title = str(f.attrs["model_name"])
        members = sorted(f["members"], key=lambda name: f["members"][name].attrs["index"])
        shown = _instants(len(f["time"]))
        written = []

        fig, axes = plt.subplots(2, len(members), figsize=(4.5 * len(members), 6), squeeze=False, sharex="col")
        for col, name in enumerate(members):
            g = f["members"][name]
            for i in shown:
                axes[0, col].plot(g["s"][:], g["strain"][i], label=_label(f, i))
                axes[1, col].plot(g["s"][:], g["curvature"][i])
            axes[0, col].set_title(f"member {name}")
            axes[1, col].set_xlabel("arc length s [m]")
        axes[0, 0].set_ylabel("axial strain")
        axes[1, 0].set_ylabel("curvature [1/m]")
        axes[0, 0].legend(fontsize="small")
        fig.suptitle(title)
        fig.tight_layout()
        written.append(out / "strain.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)

        fig, ax = plt.subplots(figsize=(6, 5))
        for k, name in enumerate(members):
            g = f["members"][name]
            ref = g["reference_position"][:]
            ax.plot(ref[:, 0], ref[:, 1], "k--", lw=0.8, label="undeformed" if k == 0 else None)
            for j, i in enumerate(shown):
                p = ref + scale * (g["position"][i] - ref)
                ax.plot(p[:, 0], p[:, 1], color=f"C{j}", label=_label(f, i) if k == 0 else None)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title if scale == 1 else f"{title} (displacements x {scale:g})")
        ax.legend(fontsize="small")
        fig.tight_layout()
        written.append(out / "shape.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)

        if f.attrs["analysis"] == "dynamic" and len(f["time"]) >= 2:
            fig, ax = plt.subplots(figsize=(6, 4))
            marker = "o" if len(f["time"]) <= 20 else None
            for name in ("kinetic", "strain", "potential", "total"):
                ax.plot(f["time"][:], f["energy"][name][:], marker=marker, label=name)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("energy [J]")
            ax.set_title(title)
            ax.legend(fontsize="small")
            fig.tight_layout()
            written.append(out / "energy.png")
            fig.savefig(written[-1], dpi=120)
            plt.close(fig)
    return written

"""The figure of docs/sweep.md from the table of examples/sweeps/folded_angles.toml: the joint-side
strains at B at t = 0.6 s against the joint angle, force balance and kinematic, for both methods.

    ancf sweep examples/sweeps/folded_angles.toml --out results/folded_angles
    python examples/sweeps/plot_folded_angles.py results/folded_angles --out docs/img/sweep_folded_angles.png
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

SIDES = {"AB.end": "AB at B", "BC.start": "BC at B"}
METHODS = {"transformation": "method T", "constraint": "method C"}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="the --out directory of the sweep")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = parser.parse_args(argv)
    runs = pd.read_parquet(args.results / "runs.parquet").sort_values("members[1].angle")
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True, layout="constrained")
    for ax, (side, label) in zip(axes, SIDES.items()):
        for k, (method, name) in enumerate(METHODS.items()):
            rows = runs[runs["model.joint_method"] == method]
            angle = rows["members[1].angle"]
            ax.plot(angle, rows[f"force_strain[{side}]@0.6"], "o-", color=f"C{k}", label=f"{name}, force balance")
            ax.plot(angle, rows[f"strain[{side}]@0.6"], "x--", color=f"C{k}", label=f"{name}, kinematic")
        ax.set_title(f"member {label}, t = 0.6 s")
        ax.set_xlabel("joint angle of BC [degrees]")
    axes[0].set_ylabel("axial strain at the joint")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize="small")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)


if __name__ == "__main__":
    main()

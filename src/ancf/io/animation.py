"""An animation of a results.h5 file: the deformed shape over the output instants (or, for a
modal analysis, each mode swinging), written as GIF (Pillow) or MP4 (ffmpeg) by matplotlib."""

from pathlib import Path

import numpy as np

from ancf.io.figures import MODE_AMPLITUDE, check_perspective, open_results

WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}
FRAMES_PER_MODE = 24


def animate(results_file: Path, out: Path, scale: float = 1.0, fps: int = 20, max_frames: int = 300) -> Path:
    """Write the animation `out` (.gif or .mp4): at most max_frames output instants, evenly
    spread with the last included, displacements times `scale`; a modal file swings its modes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation
    import matplotlib.pyplot as plt

    out = Path(out)
    writer_name = WRITERS.get(out.suffix.lower())
    if writer_name is None:
        raise ValueError(
            f"{out}: the animation is written as {' or '.join(WRITERS)}, not {out.suffix or 'no suffix'!r}"
        )
    if not matplotlib.animation.writers.is_available(writer_name):
        raise ValueError(f"{out}: writing {out.suffix} needs {writer_name}, which is not installed; write a .gif")
    with open_results(results_file) as f:
        members = sorted(f["members"], key=lambda name: f["members"][name].attrs["index"])
        shapes = [f["members"][name]["shape"] for name in members]
        reference = [g["reference_position"][:] for g in shapes]
        title = str(f.attrs.get("model_name", Path(results_file).stem))
        if "modes" in f:
            frames, label = _mode_frames(f, shapes, reference)
        else:
            count = len(f["time"])
            shown = np.unique(np.round(np.linspace(0, count - 1, min(count, max_frames))).astype(int))
            positions = [g["position"][shown] for g in shapes]
            frames = [[r + scale * (p[i] - r) for r, p in zip(reference, positions)] for i in range(len(shown))]
            time = f["time"][shown]
            dynamic = f.attrs["analysis"] == "dynamic"
            label = [f"t = {t:.6g} s" if dynamic else f"load factor {t:g}" for t in time]
    every = np.vstack([np.vstack(frame) for frame in frames] + reference)
    low, high = every.min(axis=0), every.max(axis=0)
    margin = 0.05 * max(high - low) + 1e-12
    space = every.shape[1] == 3  # in space a perspective view
    if space:
        check_perspective(every)
    fig = plt.figure(figsize=(6, 5.5), layout="constrained")
    ax = fig.add_subplot(projection="3d" if space else None)
    for r in reference:
        ax.plot(*r.T, "k--", lw=0.8)
    lines = [ax.plot(*np.zeros((every.shape[1], 0)), color="C0", lw=1.5)[0] for _ in members]
    ax.set(xlim=(low[0] - margin, high[0] + margin), ylim=(low[1] - margin, high[1] + margin))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if space:
        ax.set(zlim=(low[2] - margin, high[2] + margin))
        ax.set_zlabel("z [m]")
        ax.set_box_aspect(np.maximum(high - low, 0.1 * max(high - low)) + 2 * margin)
    else:
        ax.set_aspect("equal")
    heading = title if scale == 1 else f"{title} (displacements x {scale:g})"

    def draw(k):
        for line, p in zip(lines, frames[k]):
            if space:
                line.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
            else:
                line.set_data(p[:, 0], p[:, 1])
        ax.set_title(f"{heading}\n{label[k]}")
        return lines

    movie = matplotlib.animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.stem}.partial{out.suffix}")
    try:
        movie.save(partial, writer=writer_name, fps=fps)
        partial.replace(out)
    finally:
        partial.unlink(missing_ok=True)
        plt.close(fig)
    return out


def _mode_frames(f, shapes, reference) -> tuple[list, list[str]]:
    """Each mode through one period (FRAMES_PER_MODE frames), its largest displacement
    MODE_AMPLITUDE of the structure's size."""
    every = np.vstack(reference)
    amplitude = MODE_AMPLITUDE * np.ptp(every, axis=0).max()
    frequency = f["modes"]["frequency"][:]
    frames, label = [], []
    for k, hz in enumerate(frequency):
        base = [g["position"][0] for g in shapes]
        u = [g["mode_displacement"][k] for g in shapes]
        for phase in np.linspace(0.0, 2.0 * np.pi, FRAMES_PER_MODE, endpoint=False):
            frames.append([b + amplitude * np.sin(phase) * d for b, d in zip(base, u)])
            label.append(f"mode {k + 1}: {hz:.4g} Hz")
    return frames, label

"""ancf.io.animation: a GIF of the deformed shape over the output instants, or of the modes; bad
requests refused before anything is written."""

import numpy as np
import pytest
from PIL import Image

import ancf
from ancf.io.animation import FRAMES_PER_MODE, animate
from ancf.io.results import Results, save

E, RHO = 2.0e11, 7800.0


def cantilever():
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=4, width=0.02, height=0.02, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.gravity = (0.0, -9.81)
    return ancf.System(s)


def frames(path) -> list[np.ndarray]:
    with Image.open(path) as gif:
        out = []
        for k in range(gif.n_frames):
            gif.seek(k)
            out.append(np.asarray(gif.convert("L"), dtype=float))
    return out


def test_a_dynamic_run_gives_one_frame_per_instant_and_the_beam_moves(tmp_path):
    system = cantilever()
    traj = ancf.solve_dynamic(system, t_end=0.02, step=0.002)
    results = save(traj, tmp_path / "run.h5")
    gif = animate(results, tmp_path / "run.gif", scale=50.0)
    pictures = frames(gif)
    assert len(pictures) == len(traj.t)
    assert np.abs(pictures[-1] - pictures[0]).max() > 0  # the tip falls: the drawing changes
    fewer = frames(animate(results, tmp_path / "few.gif", max_frames=4))
    assert len(fewer) == 4


def test_modes_swing_one_after_the_other(tmp_path):
    system = cantilever()
    modes = ancf.linear_modes(system, count=2)
    path = save(Results.from_modes(modes, system), tmp_path / "modes.h5")
    assert len(frames(animate(path, tmp_path / "modes.gif"))) == 2 * FRAMES_PER_MODE


def test_bad_requests_are_refused_and_an_existing_file_is_kept(tmp_path):
    system = cantilever()
    path = save(ancf.solve_static(system, load_steps=1), tmp_path / "static.h5")
    kept = tmp_path / "movie.avi"
    kept.write_bytes(b"mine")
    with pytest.raises(ValueError, match=r"movie\.avi.*\.gif or \.mp4"):
        animate(path, kept)
    assert kept.read_bytes() == b"mine"
    not_results = tmp_path / "other.h5"
    not_results.write_bytes(b"not HDF5")
    with pytest.raises(ValueError, match="other.h5: cannot open as HDF5"):
        animate(not_results, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()

"""Checkpoint files: written whole, read back only for the model file they were written for."""

import numpy as np
import pytest

import ancf
from ancf.errors import ModelError
from ancf.io.checkpoint import checkpoint_path, load_checkpoint, save_checkpoint
from ancf.studies.benchmarks import stepped_beam

SOURCE = "[model]\nname = 'stepped'\n"


def test_a_run_resumed_from_its_file_ends_as_the_whole_run(tmp_path):
    system = ancf.System(stepped_beam("constraint", 0.004, 4))
    path = checkpoint_path(tmp_path)
    assert path == tmp_path / ".ancf-checkpoint"
    written = []

    def keep(checkpoint):
        save_checkpoint(path, SOURCE, checkpoint)
        written.append(checkpoint.t)
        if len(written) == 2:
            raise KeyboardInterrupt

    outputs = [0.1, 0.2, 0.3, 0.5]
    with pytest.raises(KeyboardInterrupt):
        ancf.solve_dynamic(system, 0.5, 1e-2, output_times=outputs, checkpoint=keep, checkpoint_seconds=0.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".ancf-checkpoint"]  # no partial file left
    resumed = ancf.solve_dynamic(system, 0.5, 1e-2, output_times=outputs, resume=load_checkpoint(path, SOURCE))
    whole = ancf.solve_dynamic(system, 0.5, 1e-2, output_times=outputs)
    assert np.array_equal(resumed.q, whole.q) and np.array_equal(resumed.t, whole.t)


def test_a_checkpoint_of_another_model_or_no_checkpoint_is_refused(tmp_path):
    path = checkpoint_path(tmp_path)
    with pytest.raises(ModelError, match="no checkpoint"):
        load_checkpoint(path, SOURCE)
    path.write_bytes(b"not a pickle")
    with pytest.raises(ModelError, match="not a readable checkpoint"):
        load_checkpoint(path, SOURCE)
    system = ancf.System(stepped_beam("constraint", 0.004, 2))
    saved = []
    ancf.solve_dynamic(system, 0.05, 1e-2, output_times=[0.02, 0.05], checkpoint=saved.append, checkpoint_seconds=0)
    save_checkpoint(path, SOURCE, saved[0])
    with pytest.raises(ModelError, match="another model file"):
        load_checkpoint(path, SOURCE + "# edited\n")
    assert load_checkpoint(path, SOURCE).t == saved[0].t

"""The single-view overfit check at a CI-sized budget (the full check: model/config/overfit.yaml,
figures in docs/TRAINING.md): a few dozen steps on one view must move every grasp figure clearly
toward its target, measured in eval mode on other subsamples of the same view."""

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from model.net.network import SSCLNet
from model.training.dataset import ViewDataset
from model.training.train import TrainConfig, train, validate

CONFIG = "model/config/overfit.yaml"


@pytest.mark.slow
def test_a_few_dozen_steps_on_one_view_move_the_grasp_figures(tmp_path, sample_paths):
    view = str(sample_paths[0])
    overrides = {"out": str(tmp_path), "train": [view] * 4, "val": [view] * 4, "steps": 100, "val_every": 100}
    config = TrainConfig.from_yaml(CONFIG, overrides)
    torch.manual_seed(config.seed)
    untrained = SSCLNet(config.network_config())
    loader = DataLoader(ViewDataset([sample_paths[0]] * 4, config.val_num_points), batch_size=1)
    before = validate(untrained, loader, torch.device("cpu"))
    train(config)
    after = np.genfromtxt(tmp_path / "validation.csv", delimiter=",", names=True)
    assert after["approach_error_nearest_median_deg"] < 0.7 * before["approach_error_nearest_median_deg"], (before, after)
    assert after["closing_error_nearest_median_deg"] < 0.8 * before["closing_error_nearest_median_deg"], (before, after)
    assert after["graspable_precision_at_recall_05"] > before["graspable_precision_at_recall_0.5"] + 0.1, (before, after)

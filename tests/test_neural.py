"""The neural matcher: checkpoints (own and RAFT-Stereo layout), signed batches, training, the matcher protocol."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)  # these tensors are tiny: one thread avoids stalls on a busy 2-core machine

from comfortkit.disparity import SearchRange  # noqa: E402
from comfortkit.errors import UserError  # noqa: E402
from comfortkit.groundtruth.synth import shipped_pair  # noqa: E402
from comfortkit.io.pairs import StereoPair, shift_image_x  # noqa: E402
from comfortkit.matchers import create  # noqa: E402
from comfortkit.neural.checkpoint import load_model, save_checkpoint  # noqa: E402
from comfortkit.neural.config import ModelConfig  # noqa: E402
from comfortkit.neural.model import RaftStereo  # noqa: E402
from comfortkit.neural.signed_batches import SignedCropSampler, supervised  # noqa: E402
from comfortkit.neural.training import TrainSettings, _tensors, sequence_loss, train  # noqa: E402

TINY = ModelConfig(encoder_dims=(8, 8, 16), feature_dim=16, hidden_dim=16, motion_dim=16, head_dim=16)


def tiny_model(seed: int = 0) -> RaftStereo:
    torch.manual_seed(seed)
    return RaftStereo(TINY)


@pytest.fixture(scope="module")
def venus() -> StereoPair:
    return shipped_pair("venus")  # the copy shipped in the package


def test_checkpoint_round_trip_gives_identical_output(tmp_path):
    model = tiny_model()
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-3)
    images = torch.rand(2, 1, 3, 32, 64) * 255
    model(images[0], images[1], iterations=2).sum().backward()
    optimizer.step()
    save_checkpoint(tmp_path / "run.pt", model, optimizer, step=7, settings={"steps": 9})
    loaded, contents = load_model(tmp_path / "run.pt")
    model.eval()
    with torch.no_grad():
        assert torch.equal(model(images[0], images[1], iterations=3), loaded(images[0], images[1], iterations=3))
    assert loaded.config == TINY and contents["step"] == 7 and contents["settings"] == {"steps": 9}
    assert contents["optimizer"]["state"]  # Adam moments travel with the weights
    assert not list(tmp_path.glob(".*tmp"))  # the temporary file was moved into place


def _original_layout(model: RaftStereo) -> dict:
    """The state dict as princeton-vl/RAFT-Stereo saves it: DataParallel prefix, norm3 aliases."""
    state = {}
    for key, value in model.state_dict().items():
        state[f"module.{key}"] = value.clone()
        if ".downsample.1." in key:
            state[f"module.{key.replace('.downsample.1.', '.norm3.')}"] = value.clone()
    return state


def test_raft_stereo_checkpoint_keys_land_in_the_right_parameters(tmp_path):
    torch.manual_seed(1)
    state = {
        key: torch.randn_like(value.float()).to(value.dtype) for key, value in _original_layout(tiny_model()).items()
    }
    torch.save(state, tmp_path / "raftstereo-test.pth")
    model, _ = load_model(tmp_path / "raftstereo-test.pth")
    assert model.config == TINY  # architecture read off the shapes
    landing = {  # original key -> where it must arrive, by attribute path
        "module.fnet.conv1.weight": model.fnet.conv1.weight,
        "module.fnet.layer2.0.downsample.0.weight": model.fnet.layer2[0].downsample[0].weight,
        "module.cnet.norm1.running_mean": model.cnet.norm1.running_mean,
        "module.cnet.layer3.0.downsample.1.bias": model.cnet.layer3[0].downsample[1].bias,
        "module.cnet.outputs08.1.1.weight": model.cnet.outputs08[1][1].weight,
        "module.cnet.outputs32.0.bias": model.cnet.outputs32[0].bias,
        "module.context_zqr_convs.2.weight": model.context_zqr_convs[2].weight,
        "module.update_block.encoder.convc1.weight": model.update_block.encoder.convc1.weight,
        "module.update_block.gru08.convz.weight": model.update_block.gru08.convz.weight,
        "module.update_block.gru32.convq.bias": model.update_block.gru32.convq.bias,
        "module.update_block.flow_head.conv2.weight": model.update_block.flow_head.conv2.weight,
        "module.update_block.mask.2.weight": model.update_block.mask[2].weight,
    }
    for key, parameter in landing.items():
        assert torch.equal(state[key], parameter), key


def test_the_full_size_network_has_the_original_shapes():
    shapes = {key: tuple(value.shape) for key, value in RaftStereo(ModelConfig()).state_dict().items()}
    assert shapes["fnet.conv2.weight"] == (256, 128, 1, 1)
    assert shapes["cnet.outputs16.0.1.weight"] == (128, 128, 3, 3)
    assert shapes["context_zqr_convs.0.weight"] == (384, 128, 3, 3)
    assert shapes["update_block.encoder.convc1.weight"] == (64, 36, 1, 1)
    assert shapes["update_block.encoder.conv.weight"] == (126, 128, 3, 3)
    assert shapes["update_block.gru08.convz.weight"] == (128, 384, 3, 3)
    assert shapes["update_block.gru16.convr.weight"] == (128, 384, 3, 3)
    assert shapes["update_block.gru32.convq.weight"] == (128, 256, 3, 3)
    assert shapes["update_block.mask.2.weight"] == (144, 256, 1, 1)
    assert shapes["update_block.flow_head.conv2.weight"] == (2, 256, 3, 3)


def test_bad_weight_files_give_one_clear_sentence(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        load_model(tmp_path / "absent.pth")
    (tmp_path / "notes.pth").write_text("hello, not a checkpoint\n")
    with pytest.raises(UserError, match="not a torch checkpoint"):
        load_model(tmp_path / "notes.pth")
    torch.save({"epoch": torch.tensor(3)}, tmp_path / "other.pth")
    with pytest.raises(UserError, match="neither a RAFT-Stereo state dict"):
        load_model(tmp_path / "other.pth")
    state = _original_layout(tiny_model())
    state["module.update_block.gru16.convz.weight"] = torch.zeros(3, 3, 3, 3)
    del state["module.fnet.conv1.bias"]
    torch.save(state, tmp_path / "broken.pth")
    with pytest.raises(UserError, match=r"1 missing \(e\.g\. fnet\.conv1\.bias\); 1 of another shape"):
        load_model(tmp_path / "broken.pth")


def test_signed_batches_shift_the_right_view_and_relabel(venus):
    sampler = SignedCropSampler([venus], (64, 96), deltas_px_at_960=(32.0,), unshifted_fraction=0.5)
    batch = sampler.batch(4, np.random.default_rng(3))
    delta_px = round(32 * venus.width_px / 960)  # 434 px wide: Δ = 14 px
    assert list(batch.delta_px) == [0, 0, delta_px, delta_px]
    moved = shift_image_x(venus.right, delta_px)
    for left, right, truth, delta in zip(batch.left, batch.right, batch.disparity_px, batch.delta_px):
        y, x = np.argwhere(
            np.all(venus.left == left[0, 0], axis=-1) & np.all(np.roll(venus.left, -1, 1) == left[0, 1], axis=-1)
        )[0]
        window = np.s_[y : y + 64, x : x + 96]
        np.testing.assert_array_equal(left, venus.left[window])
        np.testing.assert_array_equal(truth, venus.disparity_px[window] - delta)  # d' = d - Δ
        np.testing.assert_array_equal(right, (moved if delta else venus.right)[window])
    assert (batch.disparity_px[2:] < 0).mean() > 0.3  # the shifted half reaches behind the screen


def test_supervision_skips_matches_outside_the_right_view():
    disparity = np.array([[3.0, 1.0, -1.0, np.nan, -2.0]], np.float32)
    np.testing.assert_array_equal(supervised(disparity), [[False, True, True, False, False]])


def test_a_few_training_steps_lower_the_loss(tmp_path, venus):
    model = tiny_model()
    settings = TrainSettings(
        steps=12, batch_size=2, crop_hw_px=(32, 64), lr_peak=3e-3, iterations=3, checkpoint_every=6
    )
    probe = SignedCropSampler([venus], (32, 64)).batch(4, np.random.default_rng(99))
    left, right, truth, valid = _tensors(probe, "cpu")

    def probe_loss() -> float:
        with torch.no_grad():
            return sequence_loss(model(left, right, iterations=3, all_iterations=True), truth, valid)[0].item()

    before = probe_loss()
    train(model, [venus], settings, tmp_path, progress=False)
    assert probe_loss() < 0.8 * before
    log = (tmp_path / "loss.csv").read_text().splitlines()
    assert log[0] == "step,loss_px,epe_px,lr,elapsed_s" and len(log) == 13


class _Interrupted(Exception):
    pass


class _StopsAfter(list):
    """Pairs that raise once ``limit`` samples were drawn: an interrupted run."""

    def __init__(self, pairs, limit):
        super().__init__(pairs)
        self.left = limit

    def __getitem__(self, index):
        self.left -= 1
        if self.left < 0:
            raise _Interrupted
        return super().__getitem__(index)


def test_resume_continues_exactly_where_the_run_stopped(tmp_path, venus):
    settings = TrainSettings(steps=4, batch_size=1, crop_hw_px=(32, 64), lr_peak=1e-3, iterations=2, checkpoint_every=2)
    straight = tiny_model()
    train(straight, [venus], settings, tmp_path / "straight", progress=False)
    with pytest.raises(_Interrupted):
        train(tiny_model(), _StopsAfter([venus], 3), settings, tmp_path / "resumed", progress=False)
    with pytest.raises(UserError, match="--resume"):
        train(tiny_model(), [venus], settings, tmp_path / "resumed", progress=False)
    resumed, _ = load_model(tmp_path / "resumed" / "checkpoint.pt")
    train(resumed, [venus], TrainSettings(), tmp_path / "resumed", resume=True, progress=False)
    for a, b in zip(straight.state_dict().values(), resumed.state_dict().values()):
        assert torch.equal(a, b)
    assert len((tmp_path / "resumed" / "loss.csv").read_text().splitlines()) == 5


def test_frozen_features_stay_fixed(tmp_path, venus):
    model = tiny_model()
    features = {k: v.clone() for k, v in model.fnet.state_dict().items()}
    decoder = model.update_block.flow_head.conv2.weight.clone()
    settings = TrainSettings(steps=2, batch_size=1, crop_hw_px=(32, 64), iterations=2, freeze=("features",))
    train(model, [venus], settings, tmp_path, progress=False)
    assert all(torch.equal(features[k], v) for k, v in model.fnet.state_dict().items())
    assert not torch.equal(decoder, model.update_block.flow_head.conv2.weight)
    with pytest.raises(UserError, match="Cannot freeze 'everything'"):
        train(tiny_model(), [venus], TrainSettings(freeze=("everything",)), tmp_path / "x", progress=False)


def test_matchers_follow_the_protocol(tmp_path, venus):
    save_checkpoint(tmp_path / "tiny.pt", tiny_model())
    left, right = (cv2.resize(view, (90, 70), interpolation=cv2.INTER_AREA) for view in (venus.left, venus.right))
    search = SearchRange(-20, 20)
    raft = create("raft", weights=str(tmp_path / "tiny.pt"), iterations=2, device="cpu")
    result = raft.match(left, right, search)
    assert result.px.shape == result.valid.shape == (70, 90)
    assert result.px.dtype == np.float32 and result.valid.dtype == bool
    budget_px = round(0.029 * 90)
    moved = raft.match(left, shift_image_x(right, -budget_px), search)
    repositioned = create("raft-reposition", weights=str(tmp_path / "tiny.pt"), iterations=2).match(left, right, search)
    np.testing.assert_allclose(repositioned.px, moved.px - budget_px, atol=1e-5)
    with pytest.raises(UserError, match="needs weights"):
        create("raft")


def test_the_registry_works_without_torch():
    code = (
        "import sys; sys.modules['torch'] = None\n"
        "from comfortkit.matchers import create, names\n"
        "assert {'raft', 'raft-reposition'} <= set(names())\n"
        "from comfortkit.errors import UserError\n"
        "try:\n    create('raft', weights='w.pth')\nexcept UserError as e:\n    print(e)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "install the neural extra: pip install 'comfortkit[neural]' torch==2.13.0" in done.stdout


def test_train_command_writes_a_checkpoint_and_a_log(tmp_path, venus):
    typer = pytest.importorskip("typer")
    from typer.testing import CliRunner

    from comfortkit.cli.train import train as train_command

    folder = tmp_path / "data" / "venus"
    folder.mkdir(parents=True)
    cv2.imwrite(str(folder / "left.png"), cv2.cvtColor(venus.left, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(folder / "right.png"), cv2.cvtColor(venus.right, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(folder / "disp_left_x8.png"), np.nan_to_num(venus.disparity_px * 8).astype(np.uint8))
    app = typer.Typer()
    app.command()(train_command)
    run = CliRunner().invoke(
        app,
        [
            str(tmp_path / "data"),
            "--out",
            str(tmp_path / "run"),
            "--steps",
            "2",
            "--batch-size",
            "1",
            "--crop",
            "32x64",
            "--iterations",
            "2",
            "--device",
            "cpu",
            "--freeze",
            "features",
        ],
    )
    assert run.exit_code == 0, run.output
    model, contents = load_model(tmp_path / "run" / "checkpoint.pt")
    assert contents["step"] == 2 and contents["settings"]["freeze"] == ["features"]
    assert contents["settings"]["deltas_px_at_960"] == [-16.0, 0.0, 16.0, 24.0, 32.0]
    bad = CliRunner().invoke(app, [str(tmp_path / "data"), "--out", str(tmp_path / "r2"), "--crop", "big"])
    assert isinstance(bad.exception, UserError)

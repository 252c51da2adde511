"""Camera effects: reproducible by seed, different per eye and frame, and each effect changes the
image by the amount its parameter states."""
import cv2
import numpy as np
import pytest

from lvs_ros.sim.camera_effects import PRESETS, CameraEffects, EffectsConfig, EffectsError, disc_kernel, parse_effects

FLAT = np.full((240, 320, 3), 128, np.uint8)


def test_none_is_the_identity():
    image = np.random.default_rng(0).integers(0, 256, (60, 80, 3)).astype(np.uint8)
    assert CameraEffects("none").apply(image, "left", 1.0) is image
    assert parse_effects("") == PRESETS["none"]


def test_reproducible_by_seed_and_independent_per_eye_and_frame():
    a, b = CameraEffects("realistic", seed=3), CameraEffects("realistic", seed=3)
    assert np.array_equal(a.apply(FLAT, "left", 0.5), b.apply(FLAT, "left", 0.5))
    assert not np.array_equal(a.apply(FLAT, "left", 0.5), a.apply(FLAT, "right", 0.5))
    assert not np.array_equal(a.apply(FLAT, "left", 0.5), a.apply(FLAT, "left", 0.6))
    assert not np.array_equal(a.apply(FLAT, "left", 0.5), CameraEffects("realistic", seed=4).apply(FLAT, "left", 0.5))


@pytest.mark.parametrize("level", [30, 128, 220])
def test_noise_has_the_stated_sigma(level):
    """read noise and shot noise: sigma^2 = read^2 + shot * signal [DN^2]."""
    config = EffectsConfig(read_noise=2.0, shot_noise=0.1)
    out = CameraEffects(config, seed=1).apply(np.full((240, 320, 3), level, np.uint8), "left", 0.0)
    expected = np.sqrt(2.0 ** 2 + 0.1 * level + 1.0 / 12.0)     # + the 8-bit rounding
    assert abs(out.astype(float).std() - expected) < 0.03 * expected
    assert abs(out.astype(float).mean() - level) < 0.05


def test_gains_scale_the_image_and_drift_per_eye():
    config = EffectsConfig(exposure_gain=0.8, white_balance=(1.1, 1.0, 0.9), exposure_drift=0.1,
                           white_balance_drift=0.05, drift_period=10.0, eye_spread=0.05)
    effects = CameraEffects(config, seed=2)
    for side in ("left", "right"):
        for t in (0.0, 2.5, 7.0):
            gains = effects.gains(side, t)
            out = effects.apply(np.full((8, 8, 3), 100, np.uint8), side, t)
            np.testing.assert_allclose(out.reshape(-1, 3).mean(axis=0), np.rint(100 * gains), atol=0.01)
            nominal = 0.8 * np.array([1.1, 1.0, 0.9])
            assert np.all(np.abs(gains / nominal - 1.0) <= (1.05 * 1.1 * 1.05) - 1.0)
    assert not np.allclose(effects.gains("left", 1.0), effects.gains("right", 1.0))
    assert not np.allclose(effects.gains("left", 1.0), effects.gains("left", 3.0))
    # the drift is slow: one period, back where it was
    np.testing.assert_allclose(effects.gains("left", 1.0), effects.gains("left", 11.0))


def test_blur_is_a_disc_of_the_stated_radius():
    k = disc_kernel(3.0)
    assert k.shape == (7, 7) and abs(k.sum() - 1.0) < 1e-6
    image = np.zeros((41, 41, 3), np.uint8)
    image[20, 20] = 255
    out = CameraEffects(EffectsConfig(blur_radius=3.0)).apply(image, "left", 0.0)[:, :, 0]
    v, u = np.nonzero(out)
    assert np.max(np.hypot(u - 20, v - 20)) <= 3.0 * np.sqrt(2) and out.sum() > 0.9 * 255
    assert out[20, 20] < 255 / 20         # spread over the disc's ~28 px
    np.testing.assert_allclose(out[20, 17:24].astype(float), out[17:24, 20].astype(float), atol=1)


def test_jpeg_is_the_opencv_round_trip():
    image = np.random.default_rng(1).integers(0, 256, (64, 64, 3)).astype(np.uint8)
    out = CameraEffects(EffectsConfig(jpeg_quality=60)).apply(image, "left", 0.0)
    _, data = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 60])
    assert np.array_equal(out, cv2.cvtColor(cv2.imdecode(data, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB))
    assert np.abs(out.astype(int) - image).mean() > 5


def test_yaml_file_changes_a_preset(tmp_path):
    path = tmp_path / "fx.yaml"
    path.write_text("preset: realistic\njpeg_quality: 50\n")
    config = parse_effects(str(path))
    assert config.jpeg_quality == 50 and config.read_noise == PRESETS["realistic"].read_noise


@pytest.mark.parametrize("text, match", [("jpeg_quality: 101", "jpeg_quality"), ("blur: 2", "unknown"),
                                         ("read_noise: -1", "read_noise"), ("preset: fancy", "fancy"),
                                         ("read_noise: .nan", "finite")])
def test_bad_effects_are_clear_errors(tmp_path, text, match):
    path = tmp_path / "fx.yaml"
    path.write_text(text + "\n")
    with pytest.raises(EffectsError, match=match):
        parse_effects(str(path))


def test_unknown_preset_names_it():
    with pytest.raises(EffectsError, match="grainy"):
        CameraEffects("grainy")

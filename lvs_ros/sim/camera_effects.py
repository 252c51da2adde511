"""What a real camera does to an image that a renderer does not: defocus blur, exposure and
white-balance gains (drifting slowly, different per eye), sensor noise (Gaussian read noise and
signal-dependent shot noise) and JPEG compression (USB cameras send MJPEG). Pure numpy/OpenCV,
no ROS.

    effects = CameraEffects("realistic", seed=1)
    noisy = effects.apply(rgb, "left", t)    # t [s]: the frame's sim time

apply is a pure function of (image, side, t, seed): the noise is drawn from OpenCV's generator
seeded with (seed, side, t in microseconds), so the same frame gives the same image in every run, and
the two eyes (and two frames) get independent noise. The order is the light's: the lens blurs,
the gains scale, the sensor adds noise and quantises to 8 bits, the camera compresses.

A config is `none`, a preset name (`realistic`, values in PRESETS and docs/scenes.md), a YAML
file of EffectsConfig fields (optionally `preset: NAME` as the base the fields change), a
mapping of them, or an EffectsConfig.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib

import cv2
import numpy as np
import yaml

SIDES = ("left", "right")


class EffectsError(ValueError):
    """A camera-effects value that cannot be used; the message names it."""


@dataclasses.dataclass(frozen=True)
class EffectsConfig:
    """Camera effects; the defaults change nothing (`none`)."""
    read_noise: float = 0.0        # [DN] sigma of the Gaussian read noise
    shot_noise: float = 0.0        # [DN] variance of the shot noise per DN of signal
    blur_radius: float = 0.0       # [px] radius of the disc (defocus) kernel; 0: none
    jpeg_quality: int = 0          # 1..100: JPEG round trip at this quality; 0: none
    exposure_gain: float = 1.0     # [1] mean gain on all channels
    exposure_drift: float = 0.0    # [1] amplitude of the gain's slow sinusoid (fraction)
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)   # [1] r, g, b gains
    white_balance_drift: float = 0.0   # [1] amplitude of each channel gain's sinusoid
    drift_period: float = 20.0     # [s] period of the drifts
    eye_spread: float = 0.0        # [1] each eye's gains differ by up to this (fraction)

    def __post_init__(self):
        wb = tuple(float(x) for x in self.white_balance)
        object.__setattr__(self, "white_balance", wb)
        checks = [("read_noise", self.read_noise >= 0), ("shot_noise", self.shot_noise >= 0),
                  ("blur_radius", 0 <= self.blur_radius <= 50),
                  ("jpeg_quality", int(self.jpeg_quality) == self.jpeg_quality and 0 <= self.jpeg_quality <= 100),
                  ("exposure_gain", self.exposure_gain > 0),
                  ("exposure_drift", 0 <= self.exposure_drift < 1),
                  ("white_balance", len(wb) == 3 and all(x > 0 for x in wb)),
                  ("white_balance_drift", 0 <= self.white_balance_drift < 1),
                  ("drift_period", self.drift_period > 0),
                  ("eye_spread", 0 <= self.eye_spread < 1)]
        values = [self.read_noise, self.shot_noise, self.blur_radius, self.exposure_gain,
                  self.exposure_drift, self.white_balance_drift, self.drift_period, self.eye_spread, *wb]
        if not all(math.isfinite(float(v)) for v in values):
            raise EffectsError(f"camera effects must be finite numbers: {self}")
        bad = [name for name, ok in checks if not ok]
        if bad:
            raise EffectsError(f"camera effects out of range: {', '.join(f'{n}={getattr(self, n)!r}' for n in bad)} "
                               "(noise >= 0, blur 0..50 px, jpeg 0..100, gains > 0, drifts and spread 0..1, "
                               "period > 0)")

    @property
    def is_identity(self) -> bool:
        return self == EffectsConfig(drift_period=self.drift_period)


PRESETS = {
    "none": EffectsConfig(),
    # docs/scenes.md gives the reason for each value (typical USB webcam figures)
    "realistic": EffectsConfig(read_noise=1.5, shot_noise=0.06, blur_radius=1.0, jpeg_quality=80,
                               exposure_gain=1.0, exposure_drift=0.08,
                               white_balance=(1.06, 1.0, 0.94), white_balance_drift=0.03,
                               drift_period=20.0, eye_spread=0.05),
}


def parse_effects(value) -> EffectsConfig:
    """EffectsConfig of a value (module docstring); EffectsError naming what is wrong."""
    if isinstance(value, EffectsConfig):
        return value
    if isinstance(value, dict):
        where, entries = "camera effects", dict(value)
    else:
        text = str(value).strip() or "none"
        if text in PRESETS:
            return PRESETS[text]
        path = pathlib.Path(text)
        if path.suffix not in (".yaml", ".yml") or not path.is_file():
            raise EffectsError(f"camera effects {text!r}: not a preset ({', '.join(PRESETS)}) "
                               "nor a readable .yaml file")
        where = str(path)
        try:
            entries = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise EffectsError(f"{where}: not YAML: {exc}") from None
        if not isinstance(entries, dict):
            raise EffectsError(f"{where}: a mapping of effect fields expected")
    base = entries.pop("preset", "none")
    if base not in PRESETS:
        raise EffectsError(f"{where}: preset {base!r} is not one of {', '.join(PRESETS)}")
    fields = {f.name for f in dataclasses.fields(EffectsConfig)}
    unknown = set(entries) - fields
    if unknown:
        raise EffectsError(f"{where}: unknown fields {sorted(unknown)} (known: {', '.join(sorted(fields))})")
    try:
        return dataclasses.replace(PRESETS[base], **entries)
    except (TypeError, ValueError) as exc:
        raise EffectsError(f"{where}: {exc}") from None


def disc_kernel(radius: float) -> np.ndarray:
    """Normalised disc (pillbox) kernel of `radius` [px]: the defocus point spread function,
    each tap weighted by the fraction of its pixel inside the disc (4x4 supersampling)."""
    n = int(math.ceil(radius - 0.5)) if radius > 0.5 else 0
    offsets = (np.arange(4) + 0.5) / 4.0 - 0.5
    grid = np.arange(-n, n + 1, dtype=float)
    x = (grid[:, None] + offsets[None, :]).reshape(-1)
    inside = (x[:, None] ** 2 + x[None, :] ** 2) <= radius * radius
    k = inside.reshape(2 * n + 1, 4, 2 * n + 1, 4).mean(axis=(1, 3))
    return (k / k.sum()).astype(np.float32)


class CameraEffects:
    """The effects of a config (parse_effects) on each eye's images, reproducible by seed."""

    def __init__(self, config="none", seed: int = 0):
        self.config = parse_effects(config)
        self.seed = int(seed)
        c = self.config
        rng = np.random.default_rng([self.seed, 7919])
        # per eye: a fixed gain offset (exposure, then r, g, b) and the drifts' phases
        self._eye = {side: (1.0 + c.eye_spread * rng.uniform(-1.0, 1.0, 4), rng.uniform(0, 2 * math.pi, 4))
                     for side in SIDES}
        self._kernel = disc_kernel(c.blur_radius) if c.blur_radius > 0 else None

    def gains(self, side: str, t: float) -> np.ndarray:
        """(r, g, b) gains of one eye at sim time t [s]: exposure x white balance, with drift."""
        c = self.config
        spread, phase = self._eye[_side(side)]
        w = 2.0 * math.pi * float(t) / c.drift_period
        exposure = c.exposure_gain * spread[0] * (1.0 + c.exposure_drift * math.sin(w + phase[0]))
        wb = np.array(c.white_balance) * spread[1:] * (1.0 + c.white_balance_drift * np.sin(w + phase[1:]))
        return exposure * wb

    def apply(self, image: np.ndarray, side: str, t: float = 0.0) -> np.ndarray:
        """The HxWx3 uint8 RGB image as camera `side` would deliver it at sim time t [s]."""
        c = self.config
        index = SIDES.index(_side(side))
        if c.is_identity:
            return image
        x = image.astype(np.float32)
        if self._kernel is not None:
            x = cv2.filter2D(x, -1, self._kernel, borderType=cv2.BORDER_REFLECT)
        x *= self.gains(side, t).astype(np.float32)
        if c.read_noise > 0 or c.shot_noise > 0:
            np.maximum(x, 0.0, out=x)
            sigma = cv2.sqrt(x * np.float32(c.shot_noise) + np.float32(c.read_noise ** 2))
            # OpenCV's generator (several times numpy's speed), seeded per frame and eye
            cv2.setRNGSeed(_frame_seed(self.seed, index, t))
            noise = np.empty((x.size, 1), np.float32)     # one channel: randn fills every element
            cv2.randn(noise, 0.0, 1.0)
            x += noise.reshape(x.shape) * sigma
        np.clip(x, 0.0, 255.0, out=x)
        out = (x + np.float32(0.5)).astype(np.uint8)     # rounded to the nearest DN
        if c.jpeg_quality > 0:
            ok, data = cv2.imencode(".jpg", cv2.cvtColor(out, cv2.COLOR_RGB2BGR),
                                    [cv2.IMWRITE_JPEG_QUALITY, int(c.jpeg_quality)])
            if not ok:
                raise EffectsError("cv2.imencode failed to JPEG-encode the image")
            out = cv2.cvtColor(cv2.imdecode(data, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        return out


def _frame_seed(seed: int, index: int, t: float) -> int:
    """A 31-bit seed of (seed, eye, t in microseconds)."""
    mixed = np.random.SeedSequence([seed, index, int(round(float(t) * 1e6)) & (2 ** 63 - 1)])
    return int(mixed.generate_state(1)[0] & 0x7FFFFFFF)


def _side(side: str) -> str:
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return side

"""What a real photoelastic image has that the fit's model does not: the degradations of the
benchmark set, each seeded so a benchmark is reproducible.

* ``noise``: Gaussian noise of standard deviation ``noise`` (a fraction of full scale), the
  result clipped to [0, 1] as a camera clips.
* ``quantise``: rounding to ``bits``-bit levels (8 bits: 256 grey levels).
* ``blur``: a Gaussian point-spread function of standard deviation ``blur`` [px] (optics and
  focus; :func:`scipy.ndimage.gaussian_filter`).
* ``jitter``: every centre and radius handed to the fit off by a uniform error in
  ``[-jitter, jitter]`` [px] (particle detection).
* finite-width contacts and spurious candidates are set where the image is rendered
  (:func:`~lammpsgran.elastic.inversion.frames.image_frame` ``width``) and where candidates are
  found (``gap``).

Order, as light reaches the sensor: blur, then noise, then quantisation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from lammpsgran.elastic.errors import ElasticInputError, in_range, positive_int


@dataclass(frozen=True)
class Degradation:
    """A benchmark condition: noise [full scale], blur [px], jitter [px], quantise [bits, 0:
    none], width [rad, None: point loads] of the rendered contacts, gap of the candidate
    search, seed of the random generator."""

    noise: float = 0.0
    blur: float = 0.0
    jitter: float = 0.0
    quantise: int = 0
    width: float | None = None
    gap: float = 0.05
    seed: int = 0

    def __post_init__(self):
        in_range("--noise", self.noise, 0.0, 1.0)
        in_range("--blur", self.blur, 0.0, 20.0, unit="px")
        in_range("--jitter", self.jitter, 0.0, 10.0, unit="px")
        if self.quantise:
            positive_int("--quantise", self.quantise, 1, 16)
        if self.width is not None:
            in_range("--width", self.width, 0.0, 1.0, lo_open=True, unit="rad")
        in_range("--gap", self.gap, 0.0, 1.0)
        if not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ElasticInputError("--seed", self.seed, "an integer >= 0")

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def label(self) -> str:
        """A short name: 'noiseless' or the parts that are on."""
        parts = [f"noise {self.noise:g}" if self.noise else "",
                 f"blur {self.blur:g} px" if self.blur else "",
                 f"jitter {self.jitter:g} px" if self.jitter else "",
                 f"{self.quantise}-bit" if self.quantise else "",
                 f"width {self.width:g} rad" if self.width else "",
                 f"gap {self.gap:g}" if self.gap != 0.05 else ""]
        return ", ".join(p for p in parts if p) or "noiseless"


def degrade_image(image: np.ndarray, d: Degradation, rng: np.random.Generator) -> np.ndarray:
    """The image (H, W) as the camera records it under ``d``."""
    out = np.asarray(image, float)
    if d.blur:
        from scipy.ndimage import gaussian_filter
        out = gaussian_filter(out, d.blur, mode="nearest")
    if d.noise:
        out = np.clip(out + rng.normal(0.0, d.noise, out.shape), 0.0, 1.0)
    if d.quantise:
        levels = (1 << int(d.quantise)) - 1
        out = np.round(np.clip(out, 0.0, 1.0) * levels) / levels
    return out


def jitter_geometry(x, y, r, d: Degradation, rng: np.random.Generator):
    """Centres and radii [px] as a particle detector reports them under ``d``."""
    if not d.jitter:
        return np.asarray(x, float), np.asarray(y, float), np.asarray(r, float)
    n = len(r)
    e = rng.uniform(-d.jitter, d.jitter, (3, n))
    return x + e[0], y + e[1], np.maximum(r + e[2], 1.0)

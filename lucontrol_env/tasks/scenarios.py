"""Scenario options of the truth model: initial-state perturbations, wind, aerodynamic uncertainty,
and the domain-randomisation spec used for training.

A perturbation is added to the reference's nominal initial state (the paper's tables list them as
offsets). Wind and aero scale act on the truth model only; the controllers never see them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from lucontrol_env.model.state import IALPHA, IH, IQ, ITHETA, IV

_DEG = np.pi / 180.0

#: Allowed perturbation keys, their state index, factor to internal units, and the largest magnitude.
PERTURBATION_KEYS: dict[str, tuple[int, float, float]] = {
    "velocity_fps": (IV, 1.0, 400.0),
    "alpha_deg": (IALPHA, _DEG, 45.0),
    "theta_deg": (ITHETA, _DEG, 90.0),
    "q_deg_s": (IQ, _DEG, 60.0),
    "altitude_ft": (IH, 1.0, 20000.0),
}


@dataclass(frozen=True)
class Perturbation:
    """Offsets of the initial state (display units).

    Attributes:
        velocity_fps: Offset of V0 (ft/s).
        alpha_deg: Offset of alpha0 (deg).
        theta_deg: Offset of theta0 (deg).
        q_deg_s: Offset of q0 (deg/s).
        altitude_ft: Offset of h0 (ft).
    """

    velocity_fps: float = 0.0
    alpha_deg: float = 0.0
    theta_deg: float = 0.0
    q_deg_s: float = 0.0
    altitude_ft: float = 0.0

    def offset_vector(self) -> np.ndarray:
        """Offsets as a state-shaped vector in internal units."""
        dx = np.zeros(6)
        for key, (idx, factor, _) in PERTURBATION_KEYS.items():
            dx[idx] = getattr(self, key) * factor
        return dx

    def as_dict(self) -> dict[str, float]:
        """Plain dict of the offsets."""
        return asdict(self)


def parse_perturbation(spec: None | Perturbation | Mapping[str, float]) -> Perturbation:
    """Validate a perturbation option.

    Args:
        spec: ``None``, a ``Perturbation``, or a mapping with keys from ``PERTURBATION_KEYS``.

    Raises:
        ValueError: Unknown key, non-finite value, or magnitude beyond the allowed range.
    """
    if spec is None:
        return Perturbation()
    if isinstance(spec, Perturbation):
        values = spec.as_dict()
    elif isinstance(spec, Mapping):
        values = dict(spec)
    else:
        raise ValueError(
            f"perturbation must be a dict with keys {sorted(PERTURBATION_KEYS)}; got {type(spec).__name__}"
        )
    unknown = sorted(set(values) - set(PERTURBATION_KEYS))
    if unknown:
        raise ValueError(
            f"unknown perturbation keys {unknown}; allowed: {sorted(PERTURBATION_KEYS)}"
        )
    clean = {}
    for key, value in values.items():
        try:
            if isinstance(value, (bool, np.bool_, str, bytes)):
                raise TypeError(type(value).__name__)
            v = float(value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"perturbation {key} must be a number; got {value!r}") from exc
        limit = PERTURBATION_KEYS[key][2]
        if not np.isfinite(v) or abs(v) > limit:
            raise ValueError(
                f"perturbation {key}={value!r} is outside the allowed range +-{limit:g}"
            )
        clean[key] = v
    return Perturbation(**clean)


def _has_bool(spec: Any) -> bool:
    """A bool, or a sequence or array holding one (``True`` is not a factor of 1)."""
    if isinstance(spec, (bool, np.bool_)):
        return True
    if isinstance(spec, np.ndarray):
        return spec.dtype == np.bool_
    if isinstance(spec, (list, tuple)):
        return any(isinstance(v, (bool, np.bool_)) for v in spec)
    return False


def parse_aero_scale(spec: None | float | tuple | list | np.ndarray) -> np.ndarray:
    """Validate the aerodynamic-uncertainty scale ``(k_L, k_D, k_m)``.

    Args:
        spec: ``None`` (nominal), one factor for all three coefficients (the paper's +-30 % is 1.3 or
            0.7), or three factors. Each must lie in [0.3, 2.0].

    Raises:
        ValueError: On a wrong shape or a factor out of range.
    """
    if spec is None:
        return np.ones(3)
    if isinstance(spec, (str, bytes, Mapping)) or np.iscomplexobj(spec) or _has_bool(spec):
        raise ValueError(
            f"aero_scale must be one number or three (CL, CD, Cm) within [0.3, 2.0]; got {spec!r}"
        )
    try:
        arr = np.asarray(spec, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"aero_scale must be one number or three (CL, CD, Cm) within [0.3, 2.0]; got {spec!r}"
        ) from exc
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if arr.size != 3:
        raise ValueError(f"aero_scale must be one number or three (CL, CD, Cm); got {arr.size}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.3) or np.any(arr > 2.0):
        raise ValueError(
            f"aero_scale factors must be finite and within [0.3, 2.0]; got {arr.tolist()}"
        )
    return arr


@dataclass(frozen=True)
class RandomisationSpec:
    """Domain randomisation drawn at every reset (training over a family of cases).

    Attributes:
        perturbation_ranges: For each perturbation key, ``(low, high)`` of a uniform draw.
        wind_probability: Probability of the paper's wind (Eq. 32) in an episode.
        aero_scale_range: ``(low, high)`` of one uniform factor on CL, CD and Cm together.
        independent_aero_scales: Draw the three factors independently instead.
    """

    perturbation_ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    wind_probability: float = 0.0
    aero_scale_range: tuple[float, float] = (1.0, 1.0)
    independent_aero_scales: bool = False

    def __post_init__(self) -> None:
        unknown = sorted(set(self.perturbation_ranges) - set(PERTURBATION_KEYS))
        if unknown:
            raise ValueError(
                f"unknown randomisation keys {unknown}; allowed: {sorted(PERTURBATION_KEYS)}"
            )
        for key, (lo, hi) in self.perturbation_ranges.items():
            limit = PERTURBATION_KEYS[key][2]
            if not (
                np.isfinite(lo) and np.isfinite(hi) and lo <= hi and max(abs(lo), abs(hi)) <= limit
            ):
                raise ValueError(
                    f"randomisation range for {key} must satisfy low <= high within +-{limit:g}; "
                    f"got ({lo!r}, {hi!r})"
                )
        if not 0.0 <= self.wind_probability <= 1.0:
            raise ValueError(
                f"wind_probability must be within [0, 1]; got {self.wind_probability!r}"
            )
        lo, hi = self.aero_scale_range
        if not (0.3 <= lo <= hi <= 2.0):
            raise ValueError(
                f"aero_scale_range must satisfy 0.3 <= low <= high <= 2.0; got ({lo!r}, {hi!r})"
            )

    def sample(self, rng: np.random.Generator) -> tuple[Perturbation, bool, np.ndarray]:
        """Draw ``(perturbation, wind_on, aero_scale)``."""
        values = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in self.perturbation_ranges.items()}
        wind_on = bool(rng.random() < self.wind_probability)
        lo, hi = self.aero_scale_range
        if self.independent_aero_scales:
            scale = rng.uniform(lo, hi, size=3)
        else:
            scale = np.repeat(rng.uniform(lo, hi), 3)
        return Perturbation(**values), wind_on, scale


#: The paper's ranges: initial-state perturbations up to those of Table 1 and Table 2's altitude
#: (+1000 ft; altitude offsets are non-negative because the climb starts 35 ft above the runway),
#: wind on or off, aero scale 0.7-1.3 (Sec. V). Table 2's two cases the paper calls
#: "unrealistically large" (-20 deg alpha, +50 deg theta) stay outside the family, as tests of
#: generalisation.
PAPER_RANDOMISATION = RandomisationSpec(
    perturbation_ranges={
        "velocity_fps": (-80.0, 80.0),
        "alpha_deg": (-5.0, 5.0),
        "theta_deg": (-5.0, 5.0),
        "q_deg_s": (-8.0, 8.0),
        "altitude_ft": (0.0, 1000.0),
    },
    wind_probability=0.5,
    aero_scale_range=(0.7, 1.3),
)


def study_flight_seeds(seed: int, n: int, first: int = 0) -> list[int]:
    """The reset seeds of flights ``first .. first + n - 1`` of a randomised study with ``seed``.

    Flight i's seed is the first 64-bit word of child i of ``numpy.random.SeedSequence(seed)``
    (child i of ``SeedSequence(seed).spawn(...)``), so every flight has its own stream: studies
    with seeds k and k + 1 share no flight, and flight i is the same in a study of any size.
    (A vector env's ``reset(seed=s)`` gives environment i ``s + i``, Gymnasium's convention; a
    study passes these seeds as a list instead.)

    Raises:
        ValueError: ``seed``, ``n`` or ``first`` is not a non-negative integer.
    """
    for name, value in (("seed", seed), ("n", n), ("first", first)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"study {name} must be a non-negative integer; got {value!r}")
    entropy = np.random.SeedSequence(int(seed)).entropy
    return [
        int(np.random.SeedSequence(entropy, spawn_key=(i,)).generate_state(1, np.uint64)[0])
        for i in range(int(first), int(first) + int(n))
    ]


def parse_randomisation(spec: None | str | RandomisationSpec | Mapping) -> RandomisationSpec | None:
    """Validate a randomisation option: ``None``, ``"paper"``, a spec, or a dict of its fields."""
    if spec is None:
        return None
    if isinstance(spec, RandomisationSpec):
        return spec
    if isinstance(spec, str):
        if spec == "paper":
            return PAPER_RANDOMISATION
        raise ValueError(f"unknown randomisation {spec!r}; allowed: None, 'paper', or a dict")
    if isinstance(spec, Mapping):
        allowed = {
            "perturbation_ranges",
            "wind_probability",
            "aero_scale_range",
            "independent_aero_scales",
        }
        unknown = sorted(set(spec) - allowed)
        if unknown:
            raise ValueError(f"unknown randomisation fields {unknown}; allowed: {sorted(allowed)}")
        raw_ranges = spec.get("perturbation_ranges", {})
        if not isinstance(raw_ranges, Mapping):
            raise ValueError(
                "randomisation perturbation_ranges must be a dict {key: (low, high)} with keys "
                f"{sorted(PERTURBATION_KEYS)}; got {raw_ranges!r}"
            )
        ranges = {k: _number_pair(v, f"randomisation range for {k}") for k, v in raw_ranges.items()}
        return RandomisationSpec(
            perturbation_ranges=ranges,
            wind_probability=_number(spec.get("wind_probability", 0.0), "wind_probability"),
            aero_scale_range=_number_pair(
                spec.get("aero_scale_range", (1.0, 1.0)), "aero_scale_range"
            ),
            independent_aero_scales=bool(spec.get("independent_aero_scales", False)),
        )
    raise ValueError(
        f"randomisation must be None, 'paper', a RandomisationSpec or a dict; got {spec!r}"
    )


def _number(value: object, name: str) -> float:
    """``float(value)``, or a ValueError naming ``name``."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number; got {value!r}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number; got {value!r}") from exc


def _number_pair(value: object, name: str) -> tuple[float, float]:
    """``(low, high)`` as floats, or a ValueError naming ``name``."""
    if isinstance(value, (str, bytes, Mapping)):
        raise ValueError(f"{name} must be a pair (low, high) of numbers; got {value!r}")
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError as exc:
        raise ValueError(f"{name} must be a pair (low, high) of numbers; got {value!r}") from exc
    if len(items) != 2:
        raise ValueError(f"{name} must be a pair (low, high) of numbers; got {value!r}")
    return _number(items[0], name), _number(items[1], name)

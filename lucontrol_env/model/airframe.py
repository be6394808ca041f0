"""The HPA-class airframe: parameters, table loading and the compiled aero and thrust look-ups.

The tables live in ``lucontrol_env/data/airframe_tables.npz`` with a manifest
(``airframe_manifest.json``) that records axes, units, provenance and the file's SHA-256; the
builder ``python -m lucontrol_env.data.build_tables`` regenerates both. Loading checks the hash, so a
corrupted or hand-edited table is refused rather than flown.

Look-ups (all linear interpolation, edge value held beyond each axis, see ``lucontrol_env.model.interp``):

* ``CL, CD, Cm = f(alpha, Mach, stabilator)`` (Cm about the centre of gravity, stabilator included);
* ``Cmq = f(Mach)`` per radian of ``q c / (2 V)``;
* ``T = f(throttle, altitude, Mach)``, total thrust of both engines in lbf, along the body x-axis.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit

from lucontrol_env.model.interp import (
    blend3,
    interp1,
    interp3_weights,
    locate,
    slope3_first,
    slope3_last,
)

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
TABLES_FILE = DATA_DIR / "airframe_tables.npz"
MANIFEST_FILE = DATA_DIR / "airframe_manifest.json"
FORMAT_VERSION = 1
G_FPS2 = 32.174
_DEG = np.pi / 180.0

_REQUIRED_KEYS = (
    "alpha_deg",
    "mach",
    "stabilator_deg",
    "cl",
    "cd",
    "cm",
    "cmq_mach",
    "cmq_per_rad",
    "throttle_deg",
    "thrust_altitude_ft",
    "thrust_mach",
    "thrust_lbf",
)


class ModelArrays(NamedTuple):
    """Everything the compiled dynamics needs, as plain floats and float64 arrays.

    Angular grids are in radians here (``alpha_rad``, ``stabilator_rad``); throttle stays in degrees
    of power-lever angle, as people set it.
    """

    alpha_rad: np.ndarray
    mach: np.ndarray
    stabilator_rad: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    cmq_mach: np.ndarray
    cmq_per_rad: np.ndarray
    throttle_deg: np.ndarray
    thrust_altitude_ft: np.ndarray
    thrust_mach: np.ndarray
    thrust_lbf: np.ndarray
    mass_slug: float
    wing_area_ft2: float
    mac_ft: float
    inertia_yy_slug_ft2: float


@dataclass(frozen=True)
class Airframe:
    """Physical parameters of the aircraft and its tables.

    Attributes:
        weight_lbf: Weight (45,000 lb).
        wing_area_ft2: Reference wing area S.
        span_ft: Wing span b.
        mac_ft: Mean aerodynamic chord c.
        inertia_yy_slug_ft2: Pitch moment of inertia I_y.
        stabilator_min_deg: Lower stabilator limit (trailing edge up, nose up).
        stabilator_max_deg: Upper stabilator limit (trailing edge down, nose down).
        throttle_min_deg: Idle power-lever angle.
        throttle_max_deg: Full-afterburner power-lever angle.
        throttle_military_deg: Military (maximum dry) power-lever angle.
        arrays: The tables and scalars for the compiled functions.
        tables_sha256: Hash of the table file, recorded in results for provenance.
    """

    weight_lbf: float
    wing_area_ft2: float
    span_ft: float
    mac_ft: float
    inertia_yy_slug_ft2: float
    stabilator_min_deg: float
    stabilator_max_deg: float
    throttle_min_deg: float
    throttle_max_deg: float
    throttle_military_deg: float
    arrays: ModelArrays
    tables_sha256: str

    @property
    def mass_slug(self) -> float:
        """Mass m = W / g in slug."""
        return self.weight_lbf / G_FPS2

    @property
    def control_lower(self) -> np.ndarray:
        """Lower control limits ``(stabilator_rad, throttle_deg)``."""
        return np.array([self.stabilator_min_deg * _DEG, self.throttle_min_deg])

    @property
    def control_upper(self) -> np.ndarray:
        """Upper control limits ``(stabilator_rad, throttle_deg)``."""
        return np.array([self.stabilator_max_deg * _DEG, self.throttle_max_deg])


class TableFileError(ValueError):
    """A table or manifest file is missing, corrupted or of another format version."""


def file_sha256(path: Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_npz_arrays(
    path: Path, keys: tuple[str, ...], what: str, missing_phrase: str
) -> dict[str, np.ndarray]:
    """The named arrays of an npz file as C-contiguous float64 copies (no pickles).

    Raises:
        TableFileError: ``"<what> <path> <missing_phrase> [...]"`` when keys are missing, or when the
            file cannot be read as an npz archive at all.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in keys if k not in data.files]
            if missing:
                raise TableFileError(f"{what} {path} {missing_phrase} {missing}")
            return {k: np.array(data[k], dtype=np.float64, order="C") for k in keys}
    except TableFileError:
        raise
    except Exception as exc:  # noqa: BLE001 - any failure to read the archive is a bad file
        raise TableFileError(f"{what} {path} cannot be read as an npz archive ({exc})") from exc


def _read_manifest(manifest_path: Path) -> dict:
    if not manifest_path.is_file():
        raise TableFileError(f"airframe manifest not found: {manifest_path}")
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TableFileError(f"airframe manifest {manifest_path} is not valid JSON: {exc}") from exc
    if not isinstance(manifest, dict):
        raise TableFileError(
            f"airframe manifest {manifest_path} must hold a JSON object; got {type(manifest).__name__}"
        )
    version = manifest.get("format_version")
    if version != FORMAT_VERSION:
        raise TableFileError(
            f"airframe manifest {manifest_path} has format_version {version!r}; "
            f"this version of lucontrol reads format_version {FORMAT_VERSION}"
        )
    return manifest


def load_airframe(
    tables_path: str | Path | None = None, manifest_path: str | Path | None = None
) -> Airframe:
    """Load the airframe tables, checking them against the manifest's SHA-256.

    Args:
        tables_path: The ``.npz`` file; default the shipped tables.
        manifest_path: The manifest JSON; default the shipped manifest.

    Returns:
        The frozen ``Airframe``.

    Raises:
        TableFileError: If a file is missing or unreadable, its hash differs from the manifest, a
            key or parameter is missing, a grid is not strictly ascending, a table's shape does
            not match its grids, a value is not finite, or the format version is not the one this
            code reads.
    """
    if tables_path is None and manifest_path is None:
        return _load_default()
    return _load(Path(tables_path or TABLES_FILE), Path(manifest_path or MANIFEST_FILE))


@lru_cache(maxsize=1)
def _load_default() -> Airframe:
    return _load(TABLES_FILE, MANIFEST_FILE)


def _load(tables_path: Path, manifest_path: Path) -> Airframe:
    manifest = _read_manifest(manifest_path)
    if not tables_path.is_file():
        raise TableFileError(f"airframe tables not found: {tables_path}")
    digest = file_sha256(tables_path)
    if digest != manifest.get("npz_sha256"):
        raise TableFileError(
            f"airframe tables {tables_path} do not match the manifest hash (got {digest[:12]}..., "
            f"manifest says {str(manifest.get('npz_sha256'))[:12]}...): the file is corrupted or was "
            "edited; regenerate it with `python -m lucontrol_env.data.build_tables`"
        )
    raw = read_npz_arrays(tables_path, _REQUIRED_KEYS, "airframe tables", "lack the keys")
    _check_tables(raw, tables_path)
    p = _parameters(manifest, manifest_path)
    mass = p["weight_lbf"] / G_FPS2
    arrays = ModelArrays(
        alpha_rad=raw["alpha_deg"] * _DEG,
        mach=raw["mach"],
        stabilator_rad=raw["stabilator_deg"] * _DEG,
        cl=raw["cl"],
        cd=raw["cd"],
        cm=raw["cm"],
        cmq_mach=raw["cmq_mach"],
        cmq_per_rad=raw["cmq_per_rad"],
        throttle_deg=raw["throttle_deg"],
        thrust_altitude_ft=raw["thrust_altitude_ft"],
        thrust_mach=raw["thrust_mach"],
        thrust_lbf=raw["thrust_lbf"],
        mass_slug=mass,
        wing_area_ft2=p["wing_area_ft2"],
        mac_ft=p["mac_ft"],
        inertia_yy_slug_ft2=p["inertia_yy_slug_ft2"],
    )
    return Airframe(
        weight_lbf=p["weight_lbf"],
        wing_area_ft2=p["wing_area_ft2"],
        span_ft=p["span_ft"],
        mac_ft=p["mac_ft"],
        inertia_yy_slug_ft2=p["inertia_yy_slug_ft2"],
        stabilator_min_deg=p["stabilator_min_deg"],
        stabilator_max_deg=p["stabilator_max_deg"],
        throttle_min_deg=p["throttle_min_deg"],
        throttle_max_deg=p["throttle_max_deg"],
        throttle_military_deg=p["throttle_military_deg"],
        arrays=arrays,
        tables_sha256=digest,
    )


_PARAMETER_KEYS = (
    "weight_lbf",
    "wing_area_ft2",
    "span_ft",
    "mac_ft",
    "inertia_yy_slug_ft2",
    "stabilator_min_deg",
    "stabilator_max_deg",
    "throttle_min_deg",
    "throttle_max_deg",
    "throttle_military_deg",
)
_POSITIVE_PARAMETERS = ("weight_lbf", "wing_area_ft2", "span_ft", "mac_ft", "inertia_yy_slug_ft2")
#: Each table and the grids of its axes, in order.
_TABLE_AXES = {
    "cl": ("alpha_deg", "mach", "stabilator_deg"),
    "cd": ("alpha_deg", "mach", "stabilator_deg"),
    "cm": ("alpha_deg", "mach", "stabilator_deg"),
    "cmq_per_rad": ("cmq_mach",),
    "thrust_lbf": ("throttle_deg", "thrust_altitude_ft", "thrust_mach"),
}


def _parameters(manifest: dict, manifest_path: Path) -> dict[str, float]:
    """The manifest's physical parameters as finite floats (positive where they must be)."""
    p = manifest.get("parameters")
    if not isinstance(p, dict):
        raise TableFileError(f"airframe manifest {manifest_path} has no 'parameters' object")
    missing = [k for k in _PARAMETER_KEYS if k not in p]
    if missing:
        raise TableFileError(f"airframe manifest {manifest_path} lacks the parameters {missing}")
    out: dict[str, float] = {}
    for key in _PARAMETER_KEYS:
        value = p[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise TableFileError(
                f"airframe manifest {manifest_path}: parameter {key} must be a finite number; "
                f"got {value!r}"
            )
        out[key] = float(value)
        if key in _POSITIVE_PARAMETERS and out[key] <= 0.0:
            raise TableFileError(
                f"airframe manifest {manifest_path}: parameter {key} must be positive; got {value!r}"
            )
    for lo, hi in (
        ("stabilator_min_deg", "stabilator_max_deg"),
        ("throttle_min_deg", "throttle_max_deg"),
    ):
        if not out[lo] < out[hi]:
            raise TableFileError(
                f"airframe manifest {manifest_path}: {lo} ({out[lo]:g}) must be below {hi} ({out[hi]:g})"
            )
    return out


def _check_tables(raw: dict[str, np.ndarray], tables_path: Path) -> None:
    """Grids 1-D, finite, strictly ascending with two or more points; tables finite and shaped by
    their grids. The compiled look-ups index without bounds checks, so this guards memory too."""
    grids = {name for axes in _TABLE_AXES.values() for name in axes}
    for name in sorted(grids):
        g = raw[name]
        if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0.0):
            raise TableFileError(
                f"airframe tables {tables_path}: grid {name!r} must be 1-D, finite and strictly "
                f"ascending with at least two points; got shape {g.shape}"
            )
    for name, axes in _TABLE_AXES.items():
        expected = tuple(raw[a].size for a in axes)
        if raw[name].shape != expected:
            raise TableFileError(
                f"airframe tables {tables_path}: {name!r} has shape {raw[name].shape}; its axes "
                f"{list(axes)} need {expected}"
            )
        if not np.all(np.isfinite(raw[name])):
            raise TableFileError(f"airframe tables {tables_path}: {name!r} holds NaN or infinity")


@njit(cache=True)
def aero_coefficients(
    m: ModelArrays, alpha_rad: float, mach: float, stabilator_rad: float
) -> tuple[float, float, float]:
    """Lift, drag and pitching-moment coefficients ``CL, CD, Cm`` by trilinear interpolation.

    Args:
        m: Model arrays.
        alpha_rad: Angle of attack (rad).
        mach: Mach number.
        stabilator_rad: Symmetric stabilator deflection (rad, trailing edge down positive).
    """
    i, t0 = locate(m.alpha_rad, alpha_rad)
    j, t1 = locate(m.mach, mach)
    k, t2 = locate(m.stabilator_rad, stabilator_rad)
    w = interp3_weights(t0, t1, t2)
    return blend3(m.cl, i, j, k, w), blend3(m.cd, i, j, k, w), blend3(m.cm, i, j, k, w)


@njit(cache=True)
def aero_stabilator_slopes(
    m: ModelArrays, alpha_rad: float, mach: float, stabilator_rad: float
) -> tuple[float, float, float]:
    """Partial derivatives ``dCL/d dH, dCD/d dH, dCm/d dH`` (per rad) in the current table cell.

    The tables are piecewise multilinear, so within a cell each coefficient is affine in the
    stabilator; this is that affine slope (zero beyond the stabilator grid's edge).
    """
    i, t0 = locate(m.alpha_rad, alpha_rad)
    j, t1 = locate(m.mach, mach)
    k, t2 = locate(m.stabilator_rad, stabilator_rad)
    g = m.stabilator_rad
    if stabilator_rad < g[0] or stabilator_rad > g[g.shape[0] - 1]:
        return 0.0, 0.0, 0.0
    inv = 1.0 / (g[k + 1] - g[k])
    return (
        slope3_last(m.cl, i, j, k, t0, t1) * inv,
        slope3_last(m.cd, i, j, k, t0, t1) * inv,
        slope3_last(m.cm, i, j, k, t0, t1) * inv,
    )


@njit(cache=True)
def pitch_damping_per_rad(m: ModelArrays, mach: float) -> float:
    """Pitch-damping derivative Cmq (per rad of ``q c / (2 V)``) at ``mach``."""
    return interp1(m.cmq_mach, m.cmq_per_rad, mach)


@njit(cache=True)
def thrust_lbf(m: ModelArrays, throttle_deg: float, altitude_ft: float, mach: float) -> float:
    """Total thrust of both engines (lbf) at power-lever angle, altitude and Mach."""
    i, t0 = locate(m.throttle_deg, throttle_deg)
    j, t1 = locate(m.thrust_altitude_ft, altitude_ft)
    k, t2 = locate(m.thrust_mach, mach)
    return blend3(m.thrust_lbf, i, j, k, interp3_weights(t0, t1, t2))


@njit(cache=True)
def thrust_throttle_slope(
    m: ModelArrays, throttle_deg: float, altitude_ft: float, mach: float
) -> float:
    """Partial derivative dT/d(throttle) (lbf per deg) in the current table cell."""
    g = m.throttle_deg
    if throttle_deg < g[0] or throttle_deg > g[g.shape[0] - 1]:
        return 0.0
    i, t0 = locate(g, throttle_deg)
    j, t1 = locate(m.thrust_altitude_ft, altitude_ft)
    k, t2 = locate(m.thrust_mach, mach)
    return slope3_first(m.thrust_lbf, i, j, k, t1, t2) / (g[i + 1] - g[i])

"""Named policies and user policy specs.

A policy spec is one of: a registered name (``trim-hold``, ``random``, the Lu controllers, the
open-loop replay, the shipped pretrained agents), ``module:object`` (an object with SB3's
``predict``, or a zero-argument callable returning one; its ``control_dt_s`` attribute, if set,
is the interval it flies at), or the path of a saved SB3 model (``.zip``). The ``lucontrol``
command imports ``module`` from the current working directory too, as ``python -m`` would.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from baselines.lu import CONTROLLERS, make_controller
from baselines.lu_gamma import make_lu_gamma
from baselines.nmpc import make_nmpc
from baselines.open_loop import make_open_loop
from baselines.pretrained import family_names, load_pretrained, pretrained_names
from baselines.sb3_loading import load_sb3_policy
from baselines.simple import RandomPolicy, TrimHoldPolicy
from lucontrol_env.envs.config import MAX_CONTROL_DT_S, MIN_CONTROL_DT_S, check_control_dt

#: A policy factory: ``factory(env_id, env) -> policy`` (``env`` may be ``None``).
PolicyFactory = Callable[[str, Any], Any]


def _trim_hold(env_id: str, env: Any) -> TrimHoldPolicy:
    return TrimHoldPolicy()


def _random(env_id: str, env: Any) -> RandomPolicy:
    return RandomPolicy(seed=0)


def _controller(name: str) -> PolicyFactory:
    def build(env_id: str, env: Any) -> Any:
        return make_controller(name, env_id, env)

    return build


def _pretrained(name: str) -> PolicyFactory:
    def build(env_id: str, env: Any) -> Any:
        return load_pretrained(name, env_id)

    return build


#: name -> factory(env_id, env) -> policy: every registered policy, read-only.
POLICIES: Mapping[str, PolicyFactory] = MappingProxyType(
    {
        "trim-hold": _trim_hold,
        "random": _random,
        **{name: _controller(name) for name in CONTROLLERS},
        "lu3-gamma": make_lu_gamma,
        "open-loop": make_open_loop,
        "nmpc": make_nmpc,
        **{name: _pretrained(name) for name in pretrained_names(include_aliases=True)},
        **{name: _pretrained(name) for name in family_names()},
    }
)


def policy_names() -> list[str]:
    """All registered policy names."""
    return sorted(POLICIES)


def check_policy_interval(policy: Any, spec: str) -> None:
    """A user policy's ``control_dt_s`` attribute: absent, ``None`` (the env's interval) or an
    interval the env accepts.

    Raises:
        ValueError: One line naming the spec, the attribute's value and what is allowed.
    """
    dt = getattr(policy, "control_dt_s", None)
    if dt is None:
        return
    try:
        check_control_dt(dt)
    except ValueError:
        raise ValueError(
            f"policy spec {spec!r}: its control_dt_s attribute must be None (the env's interval) "
            f"or a number of seconds in [{MIN_CONTROL_DT_S:g}, {MAX_CONTROL_DT_S:g}]; got {dt!r}"
        ) from None


def make_policy(spec: str, env_id: str, env: Any = None) -> Any:
    """Build the policy a spec names.

    Args:
        spec: Registered name, ``module:object`` or a saved SB3 model path.
        env_id: Environment id the policy will fly (some policies depend on it).
        env: The environment instance, if one exists.

    Raises:
        ValueError: If the spec names nothing that exists, with what is allowed.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(
            f"a policy spec must be a non-empty string (a name, module:object, or a .zip); got {spec!r}"
        )
    if spec in POLICIES:
        return POLICIES[spec](env_id, env)
    if spec.endswith(".zip") or Path(spec).suffix == ".zip":
        return load_sb3_policy(spec)
    if ":" in spec:
        module_name, _, attr = spec.partition(":")
        if not module_name or not attr:
            raise ValueError(f"policy spec {spec!r} must look like module:object")
        try:
            # The user's own module, named by the spec, imported by name (the project's policy
            # modules are imported above).
            module = importlib.import_module(module_name)
        except Exception as exc:  # noqa: BLE001 - any failure while importing user code
            raise ValueError(
                f"policy spec {spec!r}: cannot import module {module_name!r} "
                f"({type(exc).__name__}: {exc})"
            ) from exc
        obj = getattr(module, attr, None)
        if obj is None:
            raise ValueError(
                f"policy spec {spec!r}: module {module_name!r} has no attribute {attr!r}"
            )
        if isinstance(obj, type) or (not hasattr(obj, "predict") and callable(obj)):
            try:
                obj = obj()
            except Exception as exc:  # noqa: BLE001 - any failure of the user's factory
                raise ValueError(
                    f"policy spec {spec!r}: {attr!r} could not be built with no "
                    f"arguments ({type(exc).__name__}: {exc})"
                ) from exc
        if not callable(getattr(obj, "predict", None)):
            raise ValueError(
                f"policy spec {spec!r}: the object has no predict(observation, ...) method"
            )
        check_policy_interval(obj, spec)
        return obj
    raise ValueError(
        f"unknown policy {spec!r}; allowed: {', '.join(sorted(POLICIES))}, module:object, or a .zip SB3 model"
    )

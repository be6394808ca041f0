"""LuControl: longitudinal flight of an HPA-class fighter as Gymnasium environments.

Importing the package registers the environment ids ``LuClimb-v0``, ``LuPointToPoint-v0`` and
``LuChallenge1-v0`` .. ``LuChallenge3-v0``.
"""

from lucontrol_env._numba_cache import configure_cache

configure_cache()

from lucontrol_env._version import __version__  # noqa: E402
from lucontrol_env.registration import ENV_IDS, register_envs  # noqa: E402
from lucontrol_env.sim.observation import decode_observation  # noqa: E402

register_envs()

__all__ = ["ENV_IDS", "__version__", "decode_observation", "register_envs"]

"""lucontrol_env.sim."""

"""lucontrol_env.model."""

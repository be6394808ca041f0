"""lucontrol_env.tasks."""

"""Built-in plugin `replay`: a recorded run played back as if live, for demos and re-analysis."""

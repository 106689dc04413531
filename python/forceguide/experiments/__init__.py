"""The thesis's experiments as scenarios: each writes a run folder (summary.json, time series,
PNG figures) and returns a :class:`~forceguide.experiments.runs.ScenarioResult`."""

"""In-process benchmarks of the engine (`meco bench search`, `physics`, `alpha`, `classes`): they time the engine
and the twin where they run, not over HTTP; the CLI offers them."""

"""The names the API, the CLI and the engine share, written once: the OpenAPI enums are made from them (service/
schemas.py, service/public.py), the engine and the benchmarks read them, and tests/service/test_names.py keeps the
served schema equal to them."""

from __future__ import annotations

LLM_PLANNERS = ("central", "roco", "hmas2", "react")  # worker/llm/planners.py PLANNERS
EXPERT = "expert"  # the family's own policy, no LLM (worker/engine/expert.py)
PLANNERS = (*LLM_PLANNERS, EXPERT)

PAPER_ABLATIONS = ("no-similarity", "no-splanner", "no-continuous", "no-selective")  # Table 1, appendix A.2
OUR_ABLATIONS = ("no-splanner-example", "no-selective-fifo")  # our variants, never reported as the paper's rows
ABLATIONS = PAPER_ABLATIONS + OUR_ABLATIONS

SCENARIO_MODES = ("random", "similar", "dissimilar", "near")  # near: an easier variant, not the paper's
SCENARIO_ALIASES = {"S1": "random", "S2": "similar", "S3": "dissimilar"}  # the paper's names

SOURCES = ("identical", "s_planner", "llm", "s_planner+llm", "replay", "replay+llm")  # how a plan came about
STATUSES = ("queued", "running", "succeeded", "failed")

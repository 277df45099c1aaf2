"""Hypothesis settings for the JIT properties, whose every example compiles a kernel.

Issue 13 sizes the CI profile to the compile cost: few programs, many lanes, a warm cache.
Under the default profile ("ci") the draws are therefore the same on every run
(``derandomize``), so the kernels they need are already in the session's kernel cache
(``jit_cache`` in tests/conftest.py, kept between runs) and a run compiles nothing new.
Any other profile ("thorough") draws afresh.
"""
from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

WARM_DRAWS = os.environ.get("HYPOTHESIS_PROFILE", "ci") == "ci"


def jit_settings(max_examples: int) -> settings:
    return settings(max_examples=max_examples, deadline=None,
                    suppress_health_check=list(HealthCheck), derandomize=WARM_DRAWS)

"""Generated requests (schemathesis, from the live /openapi.json): valid and invalid ones against every
operation, with an admin key; none may get a 5xx."""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable

from tests.embedded import running_service

EXAMPLES = 10  # per operation and mode (derandomized: the same requests every run); some have few distinct ones


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("fuzz"), standin_url) as svc:
        yield svc


def test_generated_requests_get_no_server_error(fuzzed) -> None:
    schema = schemathesis.openapi.from_url(f"{fuzzed.url}/openapi.json")
    headers = {"Authorization": f"Bearer {fuzzed.admin_key}"}
    cases, statuses, failures = 0, {}, []
    operations = [r.ok() for r in schema.get_all_operations()]
    for op in operations:
        for mode in schemathesis.GenerationMode:

            @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                      suppress_health_check=list(HealthCheck))
            @given(case=op.as_strategy(generation_mode=mode))
            def run(case) -> None:
                nonlocal cases
                if isinstance(case.query, dict) and "wait" in case.query:
                    case.query["wait"] = 0.2  # the long-poll is covered elsewhere; keep the run short
                response = case.call(base_url=fuzzed.url, headers=headers, timeout=30)
                cases += 1
                statuses[response.status_code] = statuses.get(response.status_code, 0) + 1
                if response.status_code >= 500:
                    failures.append(f"{case.method} {case.formatted_path} {case.query} {case.body!r:.300}: "
                                    f"{response.status_code} {response.text[:300]}")

            try:
                run()
            except Unsatisfiable:
                pass  # no invalid request exists for an operation without parameters (GET /healthz)
    assert not failures, "\n".join(failures[:10])
    assert cases >= 200, f"only {cases} cases"
    print(f"{cases} generated requests, statuses {dict(sorted(statuses.items()))}")
    assert any(400 <= s < 500 for s in statuses) and any(s < 300 for s in statuses), statuses

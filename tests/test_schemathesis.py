"""Schemathesis against the OpenAPI schema: no 5xx on any generated input.

(Schemathesis's strategies driven by Hypothesis directly: its pytest plugin does not
support this pytest.)"""

import schemathesis
from hypothesis import HealthCheck, given, settings

from app.api import Settings, create_app
from app.storage import open_store


def test_no_server_errors_on_generated_requests(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    app = create_app(Settings(db_url=url, max_queued=10_000, allowed_hosts="testserver"), open_store(url))
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    operations = [r.ok() for r in schema.get_all_operations()]
    assert len(operations) >= 12
    seen = []
    for op in operations:

        @settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck), database=None)
        @given(case=op.as_strategy())
        def check(case):
            response = case.call()
            seen.append(response.status_code)
            assert response.status_code < 500, (case.method, case.formatted_path, response.status_code,
                                                response.text[:500])

        check()
    assert len(seen) > 100 and any(400 <= s < 500 for s in seen)

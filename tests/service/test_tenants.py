"""Tenants over HTTP: two tenants with the same task never share an entry or a hit, a key of one gets 404 for the
other's tasks and entries, its stats, metrics and dashboard show nothing of the other, and an operator sees both."""

from __future__ import annotations

import re

import pytest

from service.security import create_key

TASK = {"family": "sort_cubes", "scene_seed": 5}


@pytest.fixture(scope="module")
def tenants(embedded):  # noqa: ANN001, ANN201
    """Tenant a solves TASK twice and another task once, tenant b solves TASK twice; their keys and tasks."""
    sm = embedded.runtime.sessions
    keys = {name: create_key(sm, role, tenant) for name, role, tenant in (
        ("a", "submit", "a"), ("b", "submit", "b"), ("b_admin", "admin", "b"), ("ops", "operator", "ops"))}
    done = {}
    for who, name, task in (("a", "a1", TASK), ("b", "b1", TASK), ("a", "a2", TASK), ("b", "b2", TASK),
                            ("a", "a3", {**TASK, "scene_seed": 6})):
        with embedded.client(keys[who]) as c:
            done[name] = c.post("/v1/tasks", params={"wait": 60}, json=task).json()
        assert done[name]["status"] == "succeeded", done[name]
    return keys, done


def test_the_same_task_of_two_tenants_shares_no_entry_and_no_hit(tenants) -> None:  # noqa: ANN001
    _, done = tenants
    assert done["a1"]["source"] == done["b1"]["source"] == "llm"  # b's first is a miss, a's entry or not
    assert done["a1"]["admitted"] and done["b1"]["admitted"]
    assert (done["a2"]["source"], done["b2"]["source"]) == ("identical", "identical")
    a_entry, b_entry = done["a2"]["reference_task"], done["b2"]["reference_task"]
    assert a_entry and b_entry and a_entry != b_entry
    assert (done["a1"]["tenant"], done["b1"]["tenant"]) == ("a", "b")


def test_a_key_of_one_tenant_gets_404_for_the_others_tasks_and_entries(embedded, tenants) -> None:  # noqa: ANN001
    keys, done = tenants
    a_task, a_entry = done["a1"]["id"], done["a2"]["reference_task"]
    with embedded.client(keys["b"]) as c:
        assert c.get(f"/v1/tasks/{a_task}").status_code == 404
        assert c.get(f"/v1/tasks/{a_task}/trajectories").status_code == 404
        assert c.get(f"/v1/cache/entries/{a_entry}").status_code == 404
        listed = c.get("/v1/cache/entries").json()
        validation = c.post("/v1/plans/validate", json={**TASK, "task_id": a_task})
        assert c.get(f"/v1/tasks/{done['b1']['id']}").status_code == 200
    assert {e["id"] for e in listed["data"]} == {done["b2"]["reference_task"]} and listed["count"] == 1
    assert validation.status_code == 404 and "no task" in validation.json()["detail"]
    with embedded.client(keys["b_admin"]) as c:
        assert c.post(f"/v1/cache/entries/{a_entry}/pin").status_code == 404
        assert c.delete(f"/v1/cache/entries/{a_entry}").status_code == 404
        exported = c.get("/v1/cache/export", params={"family": "sort_cubes"}).json()
    assert [e["id"] for e in exported["entries"]] == [done["b2"]["reference_task"]]
    with embedded.client(keys["a"]) as c:
        assert c.get(f"/v1/cache/entries/{a_entry}").json()["frequency"] >= 1  # not deleted by b


def _series(text: str, name: str) -> dict[str, float]:
    """tenant -> value of a metric's sort_cubes series."""
    return {t: float(v) for t, v in re.findall(rf'^{name}\{{family="sort_cubes",tenant="([^"]+)"\}} (\S+)$', text,
                                               re.MULTILINE)}


def test_stats_metrics_and_the_dashboard_of_one_tenant_show_nothing_of_the_other(embedded, tenants) -> None:  # noqa: ANN001
    keys, done = tenants
    with embedded.client(keys["b"]) as c:
        stats = c.get("/v1/cache/stats").json()
        metrics = c.get("/metrics").text
        c.cookies.clear()
        page = c.get("/dashboard").text
    fam = stats["families"]["sort_cubes"]
    assert (fam["global_table"], fam["hits"], fam["misses"], fam["jobs"]) == (1, 1, 1, {"succeeded": 2})
    assert [e["id"] for e in stats["top_entries"]["sort_cubes"]] == [done["b2"]["reference_task"]]
    assert 'tenant="b"' in metrics and 'tenant="a"' not in metrics
    assert _series(metrics, "meco_cache_global_table") == {"b": 1.0}
    assert _series(metrics, "meco_llm_calls_total").keys() == {"b"}
    assert re.findall(r'^meco_cache_requests_total\{family="sort_cubes",result="hit",tenant="(\w+)"\} (\S+)$', metrics,
                      re.MULTILINE) == [("b", "1.0")]
    a_ids = {done[n]["id"] for n in ("a1", "a2", "a3")} | {done["a2"]["reference_task"]}
    assert done["b1"]["id"][:8] in page and not any(i[:8] in page for i in a_ids)
    with embedded.client(keys["a"]) as c:
        stats_a = c.get("/v1/cache/stats").json()
        fam_a = stats_a["families"]["sort_cubes"]
    assert (fam_a["global_table"], fam_a["hits"], fam_a["misses"]) == (2, 1, 2)
    assert (stats_a["tenant"], stats["tenant"]) == ("a", "b")  # whose numbers (the bench says whose it ran as)


def test_an_operator_sees_every_tenant_and_no_key_sees_the_default_one(embedded, tenants) -> None:  # noqa: ANN001
    keys, done = tenants
    with embedded.client(keys["ops"]) as c:
        assert c.get(f"/v1/tasks/{done['a1']['id']}").json()["tenant"] == "a"
        entries = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()
        every = c.get("/v1/cache/stats").json()
        fam = every["families"]["sort_cubes"]
        metrics = c.get("/metrics").text
    assert every["tenant"] is None  # an operator's numbers sum every tenant
    assert {e["tenant"] for e in entries["data"]} >= {"a", "b"} and entries["count"] >= 3
    assert fam["global_table"] == entries["count"] and fam["hits"] >= 2
    assert {"a", "b"} <= set(_series(metrics, "meco_cache_global_table"))
    with embedded.client() as c:
        c.headers.pop("Authorization")
        anonymous = c.get("/v1/cache/stats").json()
        open_metrics = c.get("/metrics").text
    assert anonymous["families"]["sort_cubes"]["global_table"] == anonymous["families"]["sort_cubes"]["hits"] == 0
    assert anonymous["top_entries"] == {} and 'tenant="a"' not in open_metrics and 'tenant="b"' not in open_metrics


def test_a_tenant_name_that_is_not_a_name_is_refused(embedded) -> None:  # noqa: ANN001
    with pytest.raises(ValueError, match="tenant must be"):
        create_key(embedded.runtime.sessions, "submit", "a:b")

"""The Celery application: Redis as the broker, one task that runs a job by id. Acknowledged late and
rejected when the worker process is lost, one job prefetched at a time, a hard time limit per job. Results
go to SQL, never to a Celery backend. The service enqueues by name and never imports the job code."""

from __future__ import annotations

from celery import Celery
from celery.signals import worker_process_init

from worker.settings import Settings, get_settings

JOB_TASK = "meco.run_job"


def make_app(settings: Settings) -> Celery:
    app = Celery("meco", broker=settings.redis_url, include=["worker.celery_app"])
    app.conf.update(
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_time_limit=settings.job_time_limit_s,
        task_ignore_result=True,
        task_default_queue="meco",
        broker_connection_retry_on_startup=True,
        broker_transport_options={"visibility_timeout": settings.broker_visibility_s},
        worker_hijack_root_logger=False,
    )
    return app


app = make_app(get_settings())


@app.task(name=JOB_TASK)
def run_job_task(job_id: str) -> str:
    from worker.jobs import run_job

    return run_job(job_id)


@worker_process_init.connect
def _load_models(**_: object) -> None:
    """Each prefork child builds its context (database, store, LLM client) once and keeps it between jobs."""
    from worker.jobs import context

    context()

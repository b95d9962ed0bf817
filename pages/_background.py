"""The manager of the app's background callbacks (the delay sweep, the optimiser), shared so
that every page's jobs go through one cache: Diskcache in a fixed folder by default, Celery
workers on Redis when ``REDIS_URL`` is set."""

from __future__ import annotations

import os

import dash
import diskcache
from dash import DiskcacheManager

__all__ = ["MANAGER", "celery_app"]


def _celery(url: str):
    """The Celery app of the sweep jobs: Redis at ``url`` is broker and result store.

    A worker loads it through the Dash app (``celery -A app:celery_app worker``), so it
    registers the same background callbacks, under the same task names, as the web server.
    """
    from celery import Celery

    celery = Celery("wgc", broker=url, backend=url)
    # a pool process takes one sweep at a time, so a long one does not hold queued ones back.
    # Cancel is Celery's revoke(terminate=True): it stops a running sweep in the prefork pool
    # (the default), not in --pool=solo, which cannot act on it before the task ends.
    celery.conf.update(broker_connection_retry_on_startup=True, worker_prefetch_multiplier=1)
    return celery


class _CeleryManager(dash.CeleryManager):
    """Dash's CeleryManager, but the secret that signs the job handles is stored in Redis
    without the results' expiry (Celery's backend ``set`` gives every key a day): after a
    day, a gunicorn worker started anew would make a second secret, and every poll that
    lands on a worker holding the other one would fail. ``DASH_SECRET_KEY`` overrides it."""

    def get_or_create_signing_secret(self, generate):
        client = self.handle.backend.client
        client.set(self.SIGNING_SECRET_KEY, generate(), nx=True)
        client.persist(self.SIGNING_SECRET_KEY)  # one stored with a TTL by an older version
        return client.get(self.SIGNING_SECRET_KEY)


def _manager():
    """Diskcache by default (a fixed, shared folder, so every gunicorn worker sees every job);
    Celery on Redis when REDIS_URL is set."""
    url = os.environ.get("REDIS_URL")
    if url:
        return _CeleryManager(_celery(url))
    folder = os.environ.get("WGC_CACHE_DIR", os.path.join(os.getcwd(), ".cache", "wgc"))
    return DiskcacheManager(diskcache.Cache(os.path.join(folder, "background")))


MANAGER = _manager()
#: the Celery app when REDIS_URL is set (re-exported as ``app.celery_app``), else None
celery_app = MANAGER.handle if isinstance(MANAGER, dash.CeleryManager) else None

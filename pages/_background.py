"""The manager of the app's background callbacks (the delay sweep, the optimiser), shared so
that every page's jobs go through one cache."""

from __future__ import annotations

import os

import diskcache
from dash import DiskcacheManager

__all__ = ["MANAGER"]


def _manager():
    """Diskcache by default (a fixed, shared folder, so every gunicorn worker sees every job);
    Celery on Redis when REDIS_URL is set."""
    url = os.environ.get("REDIS_URL")
    if url:
        from celery import Celery
        from dash import CeleryManager

        return CeleryManager(Celery(__name__, broker=url, backend=url))
    folder = os.environ.get("WGC_CACHE_DIR", os.path.join(os.getcwd(), ".cache", "wgc"))
    return DiskcacheManager(diskcache.Cache(os.path.join(folder, "background")))


MANAGER = _manager()

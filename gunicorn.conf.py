"""gunicorn settings for the container and for `make serve`: all from the environment."""

import os
import secrets

# Dash signs page tokens and background-job handles; every worker must use the same key
# or a sweep's poll that lands on another worker is refused. With REDIS_URL the key is kept
# in Redis and shared by every server that uses it (pages/_background.py); otherwise one
# random key per server start, set here in the master, is inherited by every worker.
if not os.environ.get("REDIS_URL"):
    os.environ.setdefault("DASH_SECRET_KEY", secrets.token_hex(32))
# one BLAS thread per worker: the matrices are small, and spare threads only fight the
# workers for the cores
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

bind = f"{os.environ.get('HOST', '127.0.0.1')}:{os.environ.get('PORT', '8050')}"
workers = int(os.environ.get("WORKERS", "2"))
threads = int(os.environ.get("THREADS", "4"))
timeout = int(os.environ.get("TIMEOUT", "60"))
# no keep-alive by default: a gthread worker keeps every connection it accepted, so with
# keep-alive a few browsers can pile onto one worker while another idles (16 simulated
# users on 2 workers: p95 1.3 s with 2 s keep-alive, 0.5 s without; tests/test_load.py)
keepalive = int(os.environ.get("KEEP_ALIVE", "0"))
# request line and header caps (gunicorn); the body cap is Flask's MAX_CONTENT_LENGTH
# (wgc.limits.MAX_REQUEST_BYTES, set in pages/_serving.py)
limit_request_line = 8190
limit_request_field_size = 8190
accesslog = "-" if os.environ.get("ACCESS_LOG") == "1" else None
errorlog = "-"

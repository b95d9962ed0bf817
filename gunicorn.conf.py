"""gunicorn settings for the container and for `make serve`: all from the environment."""

import os

bind = f"{os.environ.get('HOST', '127.0.0.1')}:{os.environ.get('PORT', '8050')}"
workers = int(os.environ.get("WORKERS", "2"))
threads = int(os.environ.get("THREADS", "4"))
timeout = int(os.environ.get("TIMEOUT", "60"))
keepalive = int(os.environ.get("KEEP_ALIVE", "2"))
# a request body larger than this is refused before it reaches Dash
limit_request_line = 8190
limit_request_field_size = 8190
accesslog = "-" if os.environ.get("ACCESS_LOG") == "1" else None
errorlog = "-"

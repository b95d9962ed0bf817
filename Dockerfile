# The WGC dashboard as a classroom demo:
#   docker build -t wgc-dashboard .
#   docker run --rm -p 8050:8050 wgc-dashboard      -> http://127.0.0.1:8050
# Build stage: install the pinned runtime set into a virtual environment.
FROM python:3.11-slim-bookworm AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
COPY requirements.txt /tmp/requirements.txt
RUN python -m venv /opt/venv \
    && /opt/venv/bin/pip install --no-cache-dir -r /tmp/requirements.txt

# Final stage: the venv and the application code only (no build tools, no tests).
FROM python:3.11-slim-bookworm
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    HOST=0.0.0.0 \
    PORT=8050 \
    WORKERS=2 \
    THREADS=4 \
    WGC_CACHE_DIR=/tmp/wgc-cache
COPY --from=build /opt/venv /opt/venv
WORKDIR /app
COPY app.py gunicorn.conf.py ./
COPY wgc ./wgc
COPY pages ./pages
COPY assets ./assets
USER 10001
EXPOSE 8050
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/healthz' % os.environ.get('PORT', '8050'), timeout=4)"]
CMD ["gunicorn", "--config", "gunicorn.conf.py", "--no-control-socket", "app:server"]

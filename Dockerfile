# procmod service image: the README's start command, on a slim Python, as a non-root user.
# Steps match the README: `pip install .` then `python -m service` (PROCMOD_HOST=0.0.0.0 here).
# The package is installed (not editable) and the source removed, so the service runs from
# site-packages, viewer included (package data service/static), in the user's home folder.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /src
COPY pyproject.toml README.md ./
COPY modellib ./modellib
COPY service ./service
RUN pip install . \
    && cd / && rm -rf /src \
    && useradd --create-home --uid 10001 procmod

USER procmod
WORKDIR /home/procmod
# The numba kernels compile once, here, into a cache the service user owns: a container
# then starts in about 2 s instead of about 20 (numba recompiles on a different CPU model).
ENV PROCMOD_HOST=0.0.0.0 \
    PROCMOD_PORT=8000 \
    NUMBA_CACHE_DIR=/home/procmod/.numba-cache
RUN python -c "import modellib"
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-m", "service", "--check"]
CMD ["python", "-m", "service"]

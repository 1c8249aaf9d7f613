# sscl-grasp service image: CPU torch and the bundled weights baked in. Installs
# requirements/serve.lock, the serving pins `make` installs too, so the two cannot drift; nothing
# for training, evaluation or tests. Serving needs no system package beyond the base: Open3D (and
# the libGL it links) is the data engine's, and torch brings its own OpenMP.
#   docker build --build-arg TORCH_INDEX_URL=<PyTorch CPU wheel index> -t sscl-grasp .
#   docker run -p 8000:8000 sscl-grasp
FROM python:3.11-slim

# PyPI's torch==2.13.0 is a multi-GB CUDA build; the CPU build comes from PyTorch's CPU index.
ARG TORCH_INDEX_URL
ENV PIP_NO_CACHE_DIR=1 PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 \
    SSCL_HOST=0.0.0.0 SSCL_PORT=8000

WORKDIR /app
COPY requirements/serve.lock requirements/
COPY scripts/slim-site-packages.sh scripts/
RUN test -n "$TORCH_INDEX_URL" || (echo "pass --build-arg TORCH_INDEX_URL=<PyTorch CPU wheel index>" >&2; exit 1) \
 && pip install --index-url "$TORCH_INDEX_URL" torch==2.13.0 \
 && pip install -r requirements/serve.lock \
 && scripts/slim-site-packages.sh

COPY pyproject.toml README.md ./
COPY model model
COPY service service
COPY clients clients
COPY openapi openapi
RUN pip install --no-deps . && rm -rf build *.egg-info && useradd --create-home --uid 10001 sscl
USER sscl

EXPOSE 8000 50051
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD python -c "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz').status != 200)"
ENTRYPOINT ["python", "-m", "service"]

# One image for every LAGR computer; deploy/compose.yaml picks the host per service.
#   docker build -t lagr .
#   docker compose -f deploy/compose.yaml up
FROM python:3.11-slim
ENV PYTHONUNBUFFERED=1 OPENBLAS_NUM_THREADS=1
WORKDIR /app
COPY pyproject.toml README.md ./
COPY lagr lagr
COPY sim_bridge sim_bridge
COPY lowlevel lowlevel
COPY eye eye
COPY planner_host planner_host
COPY deploy deploy
COPY bench bench
COPY experiments experiments
RUN python -m pip install --no-cache-dir -e .
# The router's port; hosts connect to tcp/router:7447 (the compose service name).
EXPOSE 7447
CMD ["lagr", "--help"]

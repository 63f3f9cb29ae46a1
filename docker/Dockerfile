# SSS knowledge base server, with the Oxigraph server it can keep its knowledge base in.
# Build from the repository root:
#   docker build -f docker/Dockerfile -t sss .
FROM python:3.11-slim-bookworm
RUN apt-get update && apt-get install -y --no-install-recommends libusb-1.0-0 libgomp1 libjemalloc2 \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/sss
COPY pyproject.toml constraints.txt README.md LICENSE ./
COPY sss_kb sss_kb
COPY extractors extractors
COPY ontology ontology
COPY rules rules
# the versions the test suite ran with
RUN pip install --no-cache-dir -c constraints.txt ".[store]"
ENV SSS_DATA=/data
VOLUME /data
EXPOSE 8000
CMD ["sss", "serve", "--host", "0.0.0.0", "--port", "8000"]

# SSS with its knowledge base in an Oxigraph server:
#   SSS_TOKEN=$(openssl rand -hex 16) docker compose -f docker/compose.yaml up
# The API answers on 127.0.0.1:8000. Oxigraph is reached only by SSS, on the compose network: its own
# endpoints take writes from anyone who reaches them.
services:
  oxigraph:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["oxigraph", "serve", "--location", "/store", "--bind", "0.0.0.0:7878", "--timeout-s", "30"]
    volumes:
      - oxigraph-store:/store
  sss:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["sss", "--store", "http://oxigraph:7878", "serve", "--host", "0.0.0.0", "--port", "8000"]
    depends_on:
      - oxigraph
    restart: on-failure   # until Oxigraph answers
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      # writes need this bearer token; without it the server is read-only
      SSS_TOKEN: ${SSS_TOKEN:-}
volumes:
  oxigraph-store:

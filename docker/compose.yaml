# SSS_TOKEN=... docker compose -f docker/compose.yaml up
services:
  sss:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      # writes need this bearer token; without it the server is read-only
      SSS_TOKEN: ${SSS_TOKEN:-}
    volumes:
      - sss-data:/data
volumes:
  sss-data:

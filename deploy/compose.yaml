# One host, several containers: PostgreSQL, a Zenoh router (TLS + access control), the
# teacher, and trainer workers that claim started runs. Everything joins one private
# network; only the teacher's REST port is published, on the host's loopback.
#
#   deploy/zenoh/gen-certs.sh deploy/tls zenoh-router localhost
#   SAFESTEP_API_TOKEN=$(openssl rand -hex 24) POSTGRES_PASSWORD=$(openssl rand -hex 16) \
#     docker compose -f deploy/compose.yaml up -d --scale trainer=4
#   safestep runs create --teacher http://127.0.0.1:8000 ... --start
name: safestep

x-tls-volume: &tls
  type: bind
  source: ./tls
  target: /etc/safestep/tls
  read_only: true

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: safestep
      POSTGRES_DB: safestep
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "safestep", "-d", "safestep"]
      interval: 5s
      retries: 10
    restart: unless-stopped

  zenoh-router:
    image: eclipse/zenoh:1.10.2
    command: ["-c", "/etc/zenoh/router.json5"]
    volumes:
      - type: bind
        source: ./zenoh/router.json5
        target: /etc/zenoh/router.json5
        read_only: true
      - *tls
    restart: unless-stopped

  teacher:
    image: safestep:0.1.0
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    command: ["safestep", "serve", "--log-level", "info"]
    environment:
      SAFESTEP_DATABASE_URL: postgresql://safestep:${POSTGRES_PASSWORD}@postgres:5432/safestep
      SAFESTEP_API_TOKEN: ${SAFESTEP_API_TOKEN:?set SAFESTEP_API_TOKEN}
      SAFESTEP_HOST: 0.0.0.0
      SAFESTEP_PORT: "8000"
      SAFESTEP_ZENOH_MODE: client
      SAFESTEP_ZENOH_LISTEN: "[]"
      SAFESTEP_ZENOH_CONNECT: '["tls/zenoh-router:7447#root_ca_certificate_file=/etc/safestep/tls/ca.pem;connect_certificate_file=/etc/safestep/tls/teacher.pem;connect_private_key_file=/etc/safestep/tls/teacher.key;enable_mtls=true"]'
      SAFESTEP_LOG_FORMAT: json
    ports:
      - "127.0.0.1:8000:8000"
    volumes:
      - *tls
    depends_on:
      postgres: {condition: service_healthy}
      zenoh-router: {condition: service_started}
    healthcheck:
      test: ["CMD", "python", "-c", "import httpx; httpx.get('http://127.0.0.1:8000/health').raise_for_status()"]
      interval: 10s
      retries: 6
    restart: unless-stopped

  trainer:
    image: safestep:0.1.0
    command:
      - safestep
      - worker
      - --transport
      - zenoh
      - --checkpoints
      - /checkpoints
      - --teacher
      - tls/zenoh-router:7447#root_ca_certificate_file=/etc/safestep/tls/ca.pem;connect_certificate_file=/etc/safestep/tls/trainer.pem;connect_private_key_file=/etc/safestep/tls/trainer.key;enable_mtls=true
    environment:
      SAFESTEP_API_TOKEN: ${SAFESTEP_API_TOKEN:?set SAFESTEP_API_TOKEN}
      OMP_NUM_THREADS: "1"
    volumes:
      - *tls
      - checkpoints:/checkpoints
    depends_on:
      teacher: {condition: service_healthy}
    restart: unless-stopped

volumes:
  pgdata: {}
  checkpoints: {}

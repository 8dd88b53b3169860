# Two planner replicas over one PostgreSQL database, behind a load balancer:
#
#   docker compose up --build        # then http://127.0.0.1:8080/
#   docker compose kill planner-a    # jobs it held are taken over by planner-b
#
# What is shared and what is not: docs/scaling.md. Without Docker, the same
# topology runs on one machine with deploy/local.sh.
services:
  db:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: planner
      POSTGRES_PASSWORD: planner
      POSTGRES_DB: planner
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "planner", "-d", "planner"]
      interval: 2s
      timeout: 3s
      retries: 30

  # Applies the schema once, before the replicas start (they would also apply it
  # themselves, under an advisory lock).
  migrate:
    build: .
    image: rover-planner:local
    command: ["migrate"]
    environment: &db
      ROVER_PLANNER_DATABASE_URL: postgres://planner:planner@db:5432/planner
    depends_on:
      db:
        condition: service_healthy

  planner-a: &planner
    build: .
    image: rover-planner:local
    command: ["serve", "--addr", "0.0.0.0:8080"]
    environment:
      <<: *db
      ROVER_PLANNER_NODE_NAME: planner-a
      ROVER_PLANNER_LOG_FORMAT: json
    volumes:
      - data-a:/data
    depends_on:
      migrate:
        condition: service_completed_successfully
    restart: unless-stopped

  planner-b:
    <<: *planner
    environment:
      <<: *db
      ROVER_PLANNER_NODE_NAME: planner-b
      ROVER_PLANNER_LOG_FORMAT: json
    volumes:
      - data-b:/data

  lb:
    image: nginx:1.27-bookworm
    volumes:
      - ./deploy/nginx.conf:/etc/nginx/nginx.conf:ro
    ports:
      - "127.0.0.1:8080:8080"
    depends_on:
      - planner-a
      - planner-b

volumes:
  pgdata:
  data-a:
  data-b:

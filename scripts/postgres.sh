#!/usr/bin/env bash
# A throwaway PostgreSQL on loopback, from Debian's packages, for tests and CI.
#
#   scripts/postgres.sh install          apt-get install postgresql (if its binaries are missing)
#   scripts/postgres.sh start DIR [PORT] initdb DIR, start on 127.0.0.1:PORT, print the URL
#   scripts/postgres.sh stop DIR         stop it (fast shutdown) and remove DIR
#   scripts/postgres.sh pause DIR        stop it, keep DIR (a store outage, for health tests)
#   scripts/postgres.sh resume DIR       start it again on its port
#
# Why a script: PostgreSQL refuses to run as root, so as root the cluster is created and run
# as the `postgres` user the Debian package makes. It listens on 127.0.0.1 only, with its
# Unix socket inside DIR, trust authentication (loopback, throwaway), fsync off (the data
# is thrown away; durability against a killed *teacher* does not depend on it).
set -euo pipefail

bindir() {
  local found
  found=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
  if [ -z "$found" ] && command -v pg_ctl >/dev/null; then
    found=$(dirname "$(readlink -f "$(command -v pg_ctl)")")
  fi
  [ -n "$found" ] && [ -x "$found/pg_ctl" ] || return 1
  echo "$found"
}

as_owner() {
  if [ "$(id -u)" -eq 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

# Start the cluster in DIR on 127.0.0.1:PORT (socket in DIR, loopback only).
serve() {
  as_owner "$1/pg_ctl" -D "$2/data" -l "$2/server.log" -w -t 60 \
    -o "-c listen_addresses=127.0.0.1 -p $3 -k $2 -c fsync=off -c max_connections=300" \
    start >/dev/null || { cat "$2/server.log" >&2; return 1; }
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

cmd=${1:-}
case "$cmd" in
  install)
    if bindir >/dev/null; then
      exit 0
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends postgresql >/dev/null
    bindir >/dev/null
    ;;
  start)
    dir=${2:?usage: postgres.sh start DIR [PORT]}
    port=${3:-$(free_port)}
    bin=$(bindir) || { echo "postgres.sh: PostgreSQL binaries not found (run: $0 install)" >&2; exit 3; }
    mkdir -p "$dir"
    if [ "$(id -u)" -eq 0 ]; then
      chown postgres: "$dir"
      # runuser needs to traverse to DIR (tmp dirs are often 0700).
      parent=$(dirname "$(readlink -f "$dir")")
      while [ "$parent" != "/" ]; do
        chmod o+x "$parent" 2>/dev/null || true
        parent=$(dirname "$parent")
      done
    fi
    as_owner "$bin/initdb" -D "$dir/data" -U postgres --auth=trust -E UTF8 --locale=C.UTF-8 \
      >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    serve "$bin" "$dir" "$port"
    as_owner "$bin/createdb" -h 127.0.0.1 -p "$port" -U postgres safestep
    echo "$port" >"$dir/port"
    echo "postgresql://postgres@127.0.0.1:$port/safestep"
    ;;
  pause | resume)
    dir=${2:?usage: postgres.sh $cmd DIR}
    bin=$(bindir)
    if [ "$cmd" = pause ]; then
      as_owner "$bin/pg_ctl" -D "$dir/data" -m fast -w -t 60 stop >/dev/null
    else
      serve "$bin" "$dir" "$(cat "$dir/port")"
    fi
    ;;
  stop)
    dir=${2:?usage: postgres.sh stop DIR}
    bin=$(bindir) || exit 0
    if [ -f "$dir/data/postmaster.pid" ]; then
      as_owner "$bin/pg_ctl" -D "$dir/data" -m fast -w -t 60 stop >/dev/null || true
    fi
    rm -rf "$dir"
    ;;
  *)
    sed -n '2,9p' "$0" >&2
    exit 2
    ;;
esac

"""Bare reference servers for the round-trip benchmark: Zenoh query/reply and FastAPI echo.

`python -m bench.echo_servers zenoh tcp/127.0.0.1:PORT` or `... fastapi PORT`.
"""

import sys
import threading


def zenoh_echo(endpoint: str) -> None:
    import zenoh

    from schemas.zenoh import session_config

    session = zenoh.open(session_config("router", listen=[endpoint]))
    queryable = session.declare_queryable("echo/**")

    def serve() -> None:
        while True:
            with queryable.recv() as query:
                query.reply(query.key_expr, query.payload.to_bytes() if query.payload else b"")

    threading.Thread(target=serve, daemon=True).start()
    print("ready", flush=True)
    threading.Event().wait()


def fastapi_echo(port: int) -> None:
    import uvicorn
    from fastapi import FastAPI, Request
    from fastapi.responses import Response

    app = FastAPI()

    @app.post("/echo")
    async def echo(request: Request) -> Response:
        return Response(await request.body(), media_type="application/json")

    @app.get("/health")
    async def health() -> dict:
        return {"ok": True}

    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning")


if __name__ == "__main__":
    if sys.argv[1] == "zenoh":
        zenoh_echo(sys.argv[2])
    else:
        fastapi_echo(int(sys.argv[2]))

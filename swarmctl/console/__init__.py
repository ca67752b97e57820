"""`swarmctl run --console [HOST:]PORT`: the operator's console beside a flight: a page (map,
events, controls) and an HTTP API with a WebSocket stream of the typed events, served by
uvicorn in the flight's own event loop.

Floors inside: `address` and `auth` (the token, the rate limit) and `models` (the bounded
request bodies) know nothing of the web stack; `view` turns the swarm into JSON; `app` is the
ASGI application (FastAPI on Starlette); `server` runs it beside the flight and contains its
failures. It imports control (the Swarm's operator calls) and report (the map's drawing);
only the CLI imports it.
"""

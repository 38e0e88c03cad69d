"""Live run events for the browser: the core's events, fanned out to server-sent-event clients.

The hub subscribes once to `TeacherService` (the same events the Zenoh publisher gets).
The core calls listeners from whatever thread committed the change (the REST threadpool,
Zenoh query workers), so the hub never touches a client's asyncio queue directly: it hands
each event to the client's loop with `call_soon_threadsafe`.

Each event gets an id `<boot>.<n>`, and the hub keeps the last `history` events, so a
browser that reconnects with `Last-Event-ID` is replayed what it missed. Queues are
bounded: a client that falls behind (or whose id is no longer in the history, e.g. after a
teacher restart) gets one `resync` instead and refetches its page data.
"""

import asyncio
import contextlib
import secrets
import threading
from collections import deque
from dataclasses import dataclass, field

from schemas import RunEvent
from service.teacher import TeacherService

RESYNC = "resync"


@dataclass
class Delivery:
    """What a client's stream sends next: an event with its id, or a resync request."""

    id: str
    event: RunEvent | None


@dataclass(eq=False)
class Client:
    """One open event stream, living on its asyncio loop."""

    loop: asyncio.AbstractEventLoop
    runs: frozenset[str] | None
    queue: asyncio.Queue[Delivery] = field(default_factory=lambda: asyncio.Queue(256))
    behind: bool = False

    def wants(self, event: RunEvent) -> bool:
        return self.runs is None or event.run_id in self.runs

    def put(self, delivery: Delivery) -> None:
        """On the client's loop: enqueue, or collapse a full queue into one resync."""
        if self.behind:
            return
        try:
            self.queue.put_nowait(delivery)
        except asyncio.QueueFull:
            self.behind = True
            while not self.queue.empty():
                self.queue.get_nowait()
            self.queue.put_nowait(Delivery(delivery.id, None))

    def caught_up(self) -> None:
        """The stream sent the resync: queue events again."""
        self.behind = False


class EventHub:
    """Fans run events out to the connected clients."""

    def __init__(self, teacher: TeacherService, history: int = 2000) -> None:
        self.teacher = teacher
        self.boot = secrets.token_hex(4)
        self._lock = threading.Lock()
        self._count = 0
        self._history: deque[tuple[int, RunEvent]] = deque(maxlen=history)
        self._clients: set[Client] = set()
        teacher.subscribe(self._on_event)

    def close(self) -> None:
        self.teacher.unsubscribe(self._on_event)

    @property
    def clients(self) -> int:
        return len(self._clients)

    def _on_event(self, event: RunEvent) -> None:
        """Called by the core on a worker thread after a commit: must stay short."""
        with self._lock:
            self._count += 1
            number = self._count
            self._history.append((number, event))
            clients = [client for client in self._clients if client.wants(event)]
        delivery = Delivery(f"{self.boot}.{number}", event)
        for client in clients:
            with contextlib.suppress(RuntimeError):  # a closed loop: the client is going away
                client.loop.call_soon_threadsafe(client.put, delivery)

    def connect(self, runs: frozenset[str] | None, last_event_id: str | None) -> Client:
        """Register a stream (on its loop) and queue what it missed since `last_event_id`."""
        client = Client(asyncio.get_running_loop(), runs)
        with self._lock:
            self._clients.add(client)
            backlog = self._missed(last_event_id)
        if backlog is None:
            client.put(Delivery(f"{self.boot}.{self._count}", None))
        else:
            for number, event in backlog:
                if client.wants(event):
                    client.put(Delivery(f"{self.boot}.{number}", event))
        return client

    def disconnect(self, client: Client) -> None:
        with self._lock:
            self._clients.discard(client)

    def _missed(self, last_event_id: str | None) -> list[tuple[int, RunEvent]] | None:
        """Events after `last_event_id`; None when they are not all known any more."""
        if not last_event_id:
            return []
        boot, _, text = last_event_id.partition(".")
        if boot != self.boot or not text.isdigit() or int(text) > self._count:
            return None
        seen = int(text)
        oldest = self._history[0][0] if self._history else self._count + 1
        if seen + 1 < oldest:
            return None
        return [(number, event) for number, event in self._history if number > seen]

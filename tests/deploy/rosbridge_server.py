"""A minimal rosbridge-protocol websocket server for tests, on 127.0.0.1 only, that stops itself.

It speaks the part of rosbridge v2 a client of topics needs (advertise, subscribe, unsubscribe,
publish), routes each publish to the topic's subscribers, and keeps what was published per topic.
`publish` sends a message as a ROS node would. Not a ROS stack: no types are checked.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading
from collections import defaultdict

import websockets


class RosbridgeServer:
    def __init__(self, lifetime_s: float = 60.0) -> None:
        self.lifetime_s = lifetime_s
        self.received: dict[str, list[dict]] = defaultdict(list)
        self.subscribed = threading.Event()  # set at the first subscribe
        self._subs: dict[str, set] = defaultdict(set)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._ready = threading.Event()
        self._lock = threading.Lock()
        self.port = 0
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> RosbridgeServer:
        self._thread.start()
        if not self._ready.wait(10):
            raise RuntimeError("the test rosbridge server did not start")
        return self

    def __exit__(self, *exc) -> None:
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10)

    def publish(self, topic: str, msg: dict) -> None:
        if self._loop is not None:
            asyncio.run_coroutine_threadsafe(self._send(topic, msg), self._loop)

    def messages(self, topic: str) -> list[dict]:
        with self._lock:
            return list(self.received[topic])

    def _run(self) -> None:
        asyncio.run(self._serve())

    async def _serve(self) -> None:
        self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
        async with websockets.serve(self._handle, "127.0.0.1", 0) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._ready.set()
            with contextlib.suppress(TimeoutError):  # bounded: it stops itself
                await asyncio.wait_for(self._stop.wait(), self.lifetime_s)

    async def _handle(self, ws) -> None:
        try:
            async for raw in ws:
                msg = json.loads(raw)
                op, topic = msg.get("op"), msg.get("topic", "")
                if op == "subscribe":
                    self._subs[topic].add(ws)
                    self.subscribed.set()
                elif op == "unsubscribe":
                    self._subs[topic].discard(ws)
                elif op == "publish":
                    with self._lock:
                        self.received[topic].append(msg["msg"])
                    await self._send(topic, msg["msg"])
        except websockets.ConnectionClosed:
            pass
        finally:
            for subs in self._subs.values():
                subs.discard(ws)

    async def _send(self, topic: str, msg: dict) -> None:
        data = json.dumps({"op": "publish", "topic": topic, "msg": msg})
        for ws in list(self._subs[topic]):
            try:
                await ws.send(data)
            except websockets.ConnectionClosed:
                self._subs[topic].discard(ws)

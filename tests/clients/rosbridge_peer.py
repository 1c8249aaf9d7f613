"""A small rosbridge v2 protocol peer on loopback that plays kinova-ros action servers.

It answers the JSON operations roslibpy sends (advertise, subscribe, publish, unsubscribe,
unadvertise), publishes a PointCloud2 to a subscriber of a topic in ``clouds`` (a camera),
publishes an empty status at 10 Hz so action clients connect, records every goal published
on ``<action>/goal`` and answers it with a status and a result: SUCCEEDED, or ABORTED for actions
listed in ``fail``, or nothing at all for actions in ``silent`` (to exercise timeouts).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading

import websockets

SUCCEEDED, ABORTED = 3, 4


class RosbridgePeer:
    def __init__(self, fail: tuple[str, ...] = (), silent: tuple[str, ...] = (), clouds: dict[str, dict] | None = None):
        self.fail, self.silent, self.clouds = fail, silent, clouds or {}
        self.goals: list[tuple[str, dict]] = []  # (action server, goal message)
        self.operations: list[dict] = []
        self.port = None
        self._ready = threading.Event()
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._tasks: set[asyncio.Task] = set()  # the status publishers, kept until they end

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._serve())

    async def _serve(self) -> None:
        self._stop = asyncio.Event()
        async with websockets.serve(self._handle, "127.0.0.1", 0) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._ready.set()
            await self._stop.wait()
            for task in list(self._tasks):
                task.cancel()
            await asyncio.gather(*self._tasks, return_exceptions=True)

    async def _handle(self, socket) -> None:
        async for text in socket:
            message = json.loads(text)
            self.operations.append(message)
            op, topic = message.get("op"), message.get("topic", "")
            if op == "subscribe" and topic in self.clouds:  # a camera: one message per subscriber
                await socket.send(json.dumps({"op": "publish", "topic": topic, "msg": self.clouds[topic]}))
            elif op == "subscribe" and topic.endswith("/status"):
                task = asyncio.ensure_future(self._publish_status(socket, topic))
                self._tasks.add(task)
                task.add_done_callback(self._tasks.discard)
            elif op == "publish" and topic.endswith("/goal"):
                server = topic[: -len("/goal")]
                self.goals.append((server, message["msg"]["goal"]))
                if server in self.silent:
                    continue
                status = ABORTED if server in self.fail else SUCCEEDED
                goal_status = {"goal_id": message["msg"]["goal_id"], "status": status, "text": ""}
                await socket.send(
                    json.dumps({"op": "publish", "topic": f"{server}/status", "msg": {"header": {}, "status_list": [goal_status]}})
                )
                await socket.send(
                    json.dumps({"op": "publish", "topic": f"{server}/result", "msg": {"header": {}, "status": goal_status, "result": {}}})
                )

    async def _publish_status(self, socket, topic: str) -> None:
        """An empty status at 10 Hz, as an actionlib server publishes its status: a client whose
        callback was not yet in place for the first message still connects (a loaded machine lost
        that race: "Action client failed to connect, no status received")."""
        message = json.dumps({"op": "publish", "topic": topic, "msg": {"header": {}, "status_list": []}})
        with contextlib.suppress(websockets.ConnectionClosed):
            while not self._stop.is_set():
                await socket.send(message)
                await asyncio.sleep(0.1)

    def __enter__(self) -> RosbridgePeer:
        self._thread.start()
        self._ready.wait(10)
        return self

    def __exit__(self, *exc) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10)

"""A small rosbridge v2 protocol peer on loopback that plays kinova-ros action servers.

It answers the JSON operations roslibpy sends (advertise, subscribe, publish, unsubscribe,
unadvertise), publishes a PointCloud2 to a subscriber of a topic in ``clouds`` (a camera),
publishes an empty status so action clients connect, records every goal published
on ``<action>/goal`` and answers it with a status and a result: SUCCEEDED, or ABORTED for actions
listed in ``fail``, or nothing at all for actions in ``silent`` (to exercise timeouts).
"""

from __future__ import annotations

import asyncio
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

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._serve())

    async def _serve(self) -> None:
        self._stop = asyncio.Event()
        async with websockets.serve(self._handle, "127.0.0.1", 0) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._ready.set()
            await self._stop.wait()

    async def _handle(self, socket) -> None:
        async for text in socket:
            message = json.loads(text)
            self.operations.append(message)
            op, topic = message.get("op"), message.get("topic", "")
            if op == "subscribe" and topic in self.clouds:  # a camera: one message per subscriber
                await socket.send(json.dumps({"op": "publish", "topic": topic, "msg": self.clouds[topic]}))
            elif op == "subscribe" and topic.endswith("/status"):
                await socket.send(json.dumps({"op": "publish", "topic": topic, "msg": {"header": {}, "status_list": []}}))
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

    def __enter__(self) -> RosbridgePeer:
        self._thread.start()
        self._ready.wait(10)
        return self

    def __exit__(self, *exc) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10)

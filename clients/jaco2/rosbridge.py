"""Execute a plan on the robot through rosbridge (roslibpy, the optional ``robot`` extra), and take
the camera's point cloud from it.

Each step is a kinova-ros actionlib goal; the executor waits for its result and aborts the plan on
a failure or a timeout (cancelling the goal in flight). Before an arm goal, the step's finger
state is re-sent if the fingers were last commanded elsewhere, so they never open by accident.
"""

from __future__ import annotations

import logging
import socket
import threading
from urllib.parse import urlparse

from clients.jaco2.adapter import Plan, Step

log = logging.getLogger(__name__)
SUCCEEDED = 3  # actionlib_msgs/GoalStatus.SUCCEEDED


class ExecutionAborted(RuntimeError):
    def __init__(self, step: str, reason: str):
        super().__init__(f"step {step!r} aborted: {reason}")
        self.step = step


class RobotUnavailable(RuntimeError):
    """rosbridge cannot be reached, or roslibpy is not installed."""


class RosbridgeExecutor:
    def __init__(self, url: str, timeout: float = 30.0):
        parsed = urlparse(url)
        if parsed.scheme not in ("ws", "wss") or not parsed.hostname:
            raise ValueError(f"rosbridge URL must look like ws://HOST:9090, got {url!r}")
        self.host, self.port, self.timeout = parsed.hostname, parsed.port or 9090, timeout

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def check_reachable(self) -> None:
        """Raise RobotUnavailable unless something accepts connections at the rosbridge address."""
        try:
            with socket.create_connection((self.host, self.port), timeout=min(self.timeout, 5.0)):
                pass
        except OSError as error:
            raise RobotUnavailable(f"rosbridge {self.url}: unreachable ({error.strerror or error}); is rosbridge_server running?") from None

    def _connect(self):
        try:
            import roslibpy  # optional dependency: only rosbridge's users need it
        except ImportError:
            raise RobotUnavailable("roslibpy is not installed: pip install './clients[robot]'") from None
        ros = roslibpy.Ros(host=self.host, port=self.port)
        try:
            ros.run(timeout=self.timeout)
        except Exception as error:  # roslibpy raises its own RosTimeoutError, among others
            raise RobotUnavailable(f"rosbridge {self.url}: no connection within {self.timeout} s ({error})") from None
        return roslibpy, ros

    def receive_pointcloud2(self, topic: str) -> dict:
        """One ``sensor_msgs/PointCloud2`` from ``topic`` as rosbridge sends it (``data`` in base64),
        ready for ``GraspClient.grasps_pointcloud2``; RobotUnavailable when none comes in time."""
        roslibpy, ros = self._connect()
        received: list[dict] = []
        arrived = threading.Event()

        def keep(message: dict) -> None:
            if not received:
                received.append(message)
                arrived.set()

        subscription = roslibpy.Topic(ros, topic, "sensor_msgs/PointCloud2", queue_length=1)
        try:
            subscription.subscribe(keep)
            if not arrived.wait(self.timeout):
                raise RobotUnavailable(
                    f"rosbridge {self.url}: no PointCloud2 on {topic} within {self.timeout} s; is the camera publishing?"
                )
        finally:
            subscription.unsubscribe()
            ros.close()
        return received[0]

    def execute(self, plan: Plan) -> list[str]:
        """Run every step in order; returns the names of the steps that succeeded."""
        roslibpy, ros = self._connect()
        from roslibpy.ros1.actionlib import ActionClient, Goal  # kinova-ros is ROS 1 actionlib

        clients: dict[str, ActionClient] = {}
        done: list[str] = []
        fingers = None  # the finger goal last commanded
        finger_step = next(s for s in plan.steps if s.kind == "fingers")

        def send(step: Step) -> None:
            if step.action not in clients:
                clients[step.action] = ActionClient(ros, step.action, step.action_type)
            goal = Goal(clients[step.action], roslibpy.Message(step.goal))
            goal.send()
            try:
                goal.wait(self.timeout)
            except Exception as error:  # roslibpy raises its own timeout type
                goal.cancel()
                raise ExecutionAborted(step.name, f"no result within {self.timeout} s") from error
            status = goal.status.get("status") if goal.status else None
            if status != SUCCEEDED:
                raise ExecutionAborted(step.name, f"action ended with status {status}")

        try:
            for step in plan.steps:
                if step.kind == "arm" and fingers != step.fingers:
                    send(
                        Step(
                            "fingers",
                            f"hold fingers before {step.name}",
                            step.fingers,
                            finger_step.action,
                            finger_step.action_type,
                            step.fingers,
                        )
                    )
                    fingers = step.fingers
                send(step)
                fingers = step.fingers
                done.append(step.name)
                log.info("step %s done", step.name)
        finally:
            ros.close()
        return done

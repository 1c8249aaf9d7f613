"""Execute a plan on the robot through rosbridge (roslibpy, the optional ``robot`` extra).

Each step is a kinova-ros actionlib goal; the executor waits for its result and aborts the plan on
a failure or a timeout (cancelling the goal in flight). Before an arm goal, the step's finger
state is re-sent if the fingers were last commanded elsewhere, so they never open by accident.
"""

from __future__ import annotations

import logging
import socket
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

    def execute(self, plan: Plan) -> list[str]:
        """Run every step in order; returns the names of the steps that succeeded."""
        try:
            import roslibpy  # optional dependency: only the executor needs it
            from roslibpy.ros1.actionlib import ActionClient, Goal  # kinova-ros is ROS 1 actionlib
        except ImportError:
            raise RobotUnavailable("roslibpy is not installed: pip install './clients[robot]'") from None

        ros = roslibpy.Ros(host=self.host, port=self.port)
        try:
            ros.run(timeout=self.timeout)
        except Exception as error:  # roslibpy raises its own RosTimeoutError, among others
            raise RobotUnavailable(f"rosbridge {self.url}: no connection within {self.timeout} s ({error})") from None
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

"""``python -m service``: serve HTTP (and gRPC when SSCL_GRPC_PORT is set) with uvicorn,
configured by the SSCL_* environment variables (README).

* The model is loaded before the server starts: a missing or corrupt weights file (or a bad
  setting) ends the process with exit status 2 and one line on stderr, and nothing ever listens,
  so ``/readyz`` cannot report a half-loaded model.
* SIGTERM (or Ctrl-C) drains: ``/readyz`` turns 503 at once, new work gets 503 with Retry-After,
  requests in flight finish (for at most SSCL_REQUEST_TIMEOUT_S), then uvicorn shuts down and
  the process exits 0. A second signal exits without waiting.
"""

import sys
import threading
import time

import uvicorn

from service.app import create_app
from service.core import GraspService, Settings


class DrainingServer(uvicorn.Server):
    def __init__(self, config: uvicorn.Config, service: GraspService, drain_seconds: float):
        super().__init__(config)
        self.service = service
        self.drain_seconds = drain_seconds

    def handle_exit(self, sig, frame) -> None:
        if self.service.draining:
            super().handle_exit(sig, frame)
            return
        self.service.draining = True
        threading.Thread(target=self._exit_when_idle, daemon=True).start()

    def _exit_when_idle(self) -> None:
        deadline = time.monotonic() + self.drain_seconds
        while self.service.in_flight and time.monotonic() < deadline:
            time.sleep(0.05)
        # A planned stop: shut down as uvicorn does on a signal, but without re-raising it at
        # the end (uvicorn's handle_exit records it for that), so the process exits 0.
        self.should_exit = True


def main() -> int:
    try:
        settings = Settings.from_env()
        service = GraspService(settings)
    except Exception as error:  # any failure to load is fatal; say it in one line
        print(f"sscl-grasp: cannot start: {type(error).__name__}: {error}".splitlines()[0], file=sys.stderr)
        return 2
    config = uvicorn.Config(create_app(settings, service), host=settings.host, port=settings.port, log_level=settings.log_level.lower())
    DrainingServer(config, service, settings.request_timeout_s).run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m service``: serve HTTP (and gRPC when SSCL_GRPC_PORT is set) with uvicorn,
configured by the SSCL_* environment variables (README)."""

import uvicorn

from service.app import create_app
from service.core import Settings


def main() -> None:
    settings = Settings.from_env()
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port, log_level=settings.log_level.lower())


if __name__ == "__main__":
    main()

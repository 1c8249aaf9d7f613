"""Write the checked-in OpenAPI spec: ``python -m service.openapi`` -> openapi/openapi.json.

The spec is generated from the app's routes and schemas; a test fails when the file differs.
"""

import json
from pathlib import Path

from service.app import create_app
from service.core import Settings

SPEC_PATH = Path(__file__).resolve().parents[1] / "openapi" / "openapi.json"


def render_spec() -> str:
    return json.dumps(create_app(Settings()).openapi(), indent=2, sort_keys=True) + "\n"


if __name__ == "__main__":
    SPEC_PATH.write_text(render_spec())
    print(f"wrote {SPEC_PATH}")

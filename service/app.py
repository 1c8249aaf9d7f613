"""HTTP front end (FastAPI). Start with ``make serve`` or
``uvicorn --factory service.app:create_app --host 127.0.0.1 --port 8000``.

The ``GraspService`` is created in the lifespan, loaded and warmed up before ``/readyz`` turns
green, and handed to routes by dependency injection; there is no module-level state.
"""

from __future__ import annotations

import asyncio
import io
import json
import logging
import os
from contextlib import asynccontextmanager
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Depends, FastAPI, Path, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from pydantic import ValidationError
from starlette.datastructures import Headers, UploadFile

from clients.schemas import ErrorResponse, GraspRequest, GraspResponse, ModelInfo, TargetRequest, ViewerData
from model.pipeline.observation import InvalidObservation
from service.core import GraspService, NotFound, ServiceBusy, Settings
from service.decoding import POINT_FORMATS, TooLarge, format_from_filename
from service.viewer import viewer_page

log = logging.getLogger("service")

MULTIPART_SCHEMA = {
    "type": "object",
    "properties": {
        "depth": {"type": "string", "format": "binary", "description": "depth.png (16-bit) or depth.npy (float metres)"},
        "color": {"type": "string", "format": "binary", "description": "color.png or color.jpg"},
        "points": {"type": "string", "format": "binary", "description": "a point cloud in points_format (or named by the file's suffix)"},
        "points_format": {"type": "string", "description": "one of " + ", ".join(POINT_FORMATS) + "; default: the file's suffix, else npy"},
        "depth_format": {"type": "string", "description": "png or npy; default: told by the file's first bytes"},
        "intrinsics": {"type": "string", "description": "CameraIntrinsics as JSON"},
        "camera_pose": {"type": "string", "description": "4x4 T_base_cam as JSON"},
        "workspace": {"type": "string", "description": "WorkspaceBox as JSON"},
        "options": {"type": "string", "description": "GraspOptions as JSON"},
    },
}
ERRORS = {
    404: {"model": ErrorResponse, "description": "unknown scene or instance"},
    413: {"model": ErrorResponse, "description": "request too large"},
    422: {"model": ErrorResponse, "description": "invalid input; the body names the field and the problem"},
    503: {"model": ErrorResponse, "description": "at capacity; retry after the Retry-After header"},
    504: {"model": ErrorResponse, "description": "the request timed out"},
}


def get_service(request: Request) -> GraspService:
    return request.app.state.service


Service = Annotated[GraspService, Depends(get_service)]


def _error(status: int, field: str, problem: str, headers: dict | None = None) -> JSONResponse:
    return JSONResponse({"detail": {"field": field, "problem": problem}}, status_code=status, headers=headers)


async def _read_upload(form, name: str) -> tuple[bytes, str] | None:
    value = form.get(name)
    if value is None:
        return None
    if isinstance(value, UploadFile):
        return await value.read(), value.filename or name
    return str(value).encode(), name


async def parse_grasp_request(request: Request) -> GraspRequest:
    """A ``GraspRequest`` from a JSON body or a multipart upload (the uploaded files as they are;
    the scene id hashes the decoded files, so both encodings of the same content share it)."""
    content_type = request.headers.get("content-type", "")
    if content_type.startswith("multipart/form-data"):
        form = await request.form()
        unknown = set(form.keys()) - set(MULTIPART_SCHEMA["properties"])
        if unknown:
            raise InvalidObservation(sorted(unknown)[0], f"unknown form field; expected {sorted(MULTIPART_SCHEMA['properties'])}")
        repeated = sorted({name for name in form.keys() if len(form.getlist(name)) > 1})
        if repeated:
            raise InvalidObservation(repeated[0], "was sent more than once; send each part once")
        fields: dict = {}
        for name in ("depth", "color", "points"):
            upload = await _read_upload(form, name)
            if upload is not None:
                fields[name] = upload[0]  # as sent: decoded once, later, by the format's decoder
                if name == "points" and "points_format" not in form:
                    fields["points_format"] = format_from_filename(upload[1], POINT_FORMATS)
                    if fields["points_format"] is None and os.path.splitext(upload[1])[1]:
                        raise InvalidObservation(
                            "points_format",
                            f"the file name {upload[1]!r} names no known format; send points_format ({', '.join(POINT_FORMATS)})",
                        )
        for name in ("points_format", "depth_format"):
            if name in form:
                fields[name] = str(form[name])
        for name in ("intrinsics", "camera_pose", "workspace", "options"):
            upload = await _read_upload(form, name)
            if upload is not None:
                try:
                    fields[name] = json.loads(upload[0])
                except json.JSONDecodeError:
                    raise InvalidObservation(name, "is not valid JSON") from None
        parsed = GraspRequest.model_validate(fields)
    elif content_type.startswith("application/json") or not content_type:
        parsed = GraspRequest.model_validate_json((await request.body()) or b"{}")
    else:
        raise InvalidObservation("content-type", f"{content_type!r} is not supported; send application/json or multipart/form-data")
    return parsed


router = APIRouter()


@router.post(
    "/grasps",
    response_model=GraspResponse,
    responses={
        **ERRORS,
        200: {"content": {"application/octet-stream": {}}, "description": "JSON, or a GraspGroup .npy with format=graspnet"},
    },
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {"schema": {"$ref": "#/components/schemas/GraspRequest"}},
                "multipart/form-data": {"schema": MULTIPART_SCHEMA},
            },
        }
    },
    summary="Grasps for the whole scene, grouped per instance",
)
async def grasps(request: Request, service: Service, format: Annotated[str, Query(pattern="^(json|graspnet)$")] = "json"):
    planned = await while_connected(request, service.scene(await parse_grasp_request(request)))
    if isinstance(planned, Response):
        return planned
    scene_id, scene = planned
    if format == "graspnet":  # the grasps as graspnetAPI's GraspGroup rows, without building the JSON answer
        buffer = io.BytesIO()
        np.save(buffer, scene.result.grasps.to_graspnet_array())
        return Response(buffer.getvalue(), media_type="application/octet-stream", headers={"X-Scene-Id": scene_id})
    return service.response(scene_id, scene, scene.result)


@router.post("/grasps/{instance}", response_model=GraspResponse, responses=ERRORS, summary="Grasps for one target instance")
async def target_grasps(
    request: Request,
    instance: Annotated[int, Path(ge=0, description="instance id; 0 to name it by pixel or point")],
    target: TargetRequest,
    service: Service,
):
    return await while_connected(request, service.target(instance or None, target))


@router.get("/healthz", summary="The process is alive")
async def healthz() -> dict:
    return {"status": "ok"}


@router.get("/readyz", summary="The model is loaded and warmed up", responses={503: {"model": ErrorResponse}})
async def readyz(request: Request):
    service = getattr(request.app.state, "service", None)
    if service is None or not service.ready:
        return _error(503, "model", "not loaded yet")
    if service.draining:
        return _error(503, "service", "shutting down", {"Retry-After": "5"})
    return {"status": "ready"}


@router.get("/metrics", summary="Prometheus metrics", response_class=Response)
async def metrics(service: Service):
    return Response(generate_latest(service.metrics.registry), media_type=CONTENT_TYPE_LATEST)


@router.get("/v1/model", response_model=ModelInfo, summary="Model name, version, architecture, gripper, data card")
async def model(service: Service):
    return service.model_info


@router.get(
    "/scenes/{scene_id}/overlay.png",
    response_class=Response,
    responses={404: {"model": ErrorResponse}},
    summary="The colour image with the final grasps drawn",
)
async def overlay(scene_id: str, service: Service):
    return Response(service.overlay_png(scene_id), media_type="image/png")


@router.get(
    "/scenes/{scene_id}/viewer",
    response_class=HTMLResponse,
    responses={404: {"model": ErrorResponse}},
    summary="A 3-D viewer of the scene: its cloud, each grasp's gripper, the support plane (served here, works offline)",
)
async def viewer(scene_id: str, service: Service):
    service.cached(scene_id)  # 404 naming scene_id before any page is sent
    return HTMLResponse(viewer_page(scene_id))


@router.get(
    "/scenes/{scene_id}/viewer.json",
    response_model=ViewerData,
    responses={404: {"model": ErrorResponse}},
    summary="What the viewer draws: points (at most 20,000), grasps with their gripper boxes, the support plane",
)
async def viewer_json(scene_id: str, service: Service):
    return await service.viewer(scene_id)


def _lifespan(settings: Settings, service: GraspService | None):
    """Load (or take) the service and warm it up before serving; the gRPC server beside it if asked."""

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        app.state.service = service or GraspService(settings)
        app.state.service.warm_up()
        grpc_server = None
        if settings.grpc_port:
            from service.grpc_server import start_grpc_server

            grpc_server, _ = await start_grpc_server(app.state.service, settings.host, settings.grpc_port)
        log.info("model loaded and warmed up; serving")
        yield
        if grpc_server is not None:
            await grpc_server.stop(grace=1)
        app.state.service.close()

    return lifespan


class LimitsAndMetrics:
    """The bearer token, the body-size limit, and the request counter of every route. Plain ASGI:
    Starlette's BaseHTTPMiddleware would hide a client's disconnect from the routes."""

    def __init__(self, app, settings: Settings):
        self.app = app
        self.settings = settings

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = Headers(scope=scope)
        path, length, status = scope.get("path", ""), headers.get("content-length"), {}

        async def recording_send(message) -> None:
            if message["type"] == "http.response.start":
                status["code"] = message["status"]
            await send(message)

        if path != "/healthz" and not self.settings.authorized(headers.get("authorization")):
            problem = "send 'Authorization: Bearer <token>' with the service's SSCL_API_TOKEN (a browser: the token as the password)"
            # The viewer is opened by a browser, which can send Basic credentials (the token as password) when challenged.
            challenge = {"WWW-Authenticate": 'Basic realm="sscl-grasp"' if "/viewer" in path else "Bearer"}
            await _error(401, "authorization", problem, challenge)(scope, receive, recording_send)
        elif length is not None and length.isdigit() and int(length) > self.settings.max_body_bytes:
            problem = f"{length} bytes exceeds the {self.settings.max_body_bytes}-byte limit"
            await _error(413, "body", problem)(scope, receive, recording_send)
        else:
            await self.app(scope, receive, recording_send)
        route = scope.get("route")
        service = getattr(scope["app"].state, "service", None)
        if service is not None:
            # the route's template, never the raw path: a client sending random paths must not grow the label set
            service.metrics.requests.labels(route.path if route is not None else "unmatched", str(status.get("code", 500))).inc()


def _add_error_handlers(app: FastAPI, settings: Settings) -> None:
    """Every error becomes a JSON body naming the field and the problem, with its status code."""

    @app.exception_handler(InvalidObservation)
    async def invalid(_request: Request, error: InvalidObservation):
        return _error(413 if isinstance(error, TooLarge) else 422, error.field, error.problem)

    # Validation errors list loc and msg, not the offending input: an input such as NaN cannot be
    # written back as JSON, and echoing a multi-megabyte image helps nobody.
    @app.exception_handler(ValidationError)
    async def invalid_schema(_request: Request, error: ValidationError):
        return JSONResponse(
            {"detail": json.loads(error.json(include_url=False, include_input=False, include_context=False))}, status_code=422
        )

    @app.exception_handler(RequestValidationError)
    async def invalid_request(_request: Request, error: RequestValidationError):
        errors = [{key: value for key, value in item.items() if key in ("type", "loc", "msg")} for item in error.errors()]
        return JSONResponse({"detail": json.loads(json.dumps(errors, default=str))}, status_code=422)

    @app.exception_handler(NotFound)
    async def not_found(_request: Request, error: NotFound):
        return _error(404, error.field, error.problem)

    @app.exception_handler(ServiceBusy)
    async def busy(_request: Request, error: ServiceBusy):
        return _error(503, "service", str(error), {"Retry-After": str(error.retry_after)})

    @app.exception_handler(TimeoutError)
    async def timed_out(_request: Request, _timeout: TimeoutError):
        return _error(504, "service", f"the request took longer than {settings.request_timeout_s} s")


CLIENT_GONE = 499  # nginx's "client closed request": counted in /metrics, sent to no one
DISCONNECT_POLL_S = 0.1


async def while_connected(request: Request, work):
    """Await ``work`` unless the client goes away first: then it is cancelled, and a request still
    waiting for a worker leaves the queue (its slot serves the next request instead)."""
    task = asyncio.ensure_future(work)
    while True:
        done, _ = await asyncio.wait({task}, timeout=DISCONNECT_POLL_S)
        if done:
            return task.result()
        if await request.is_disconnected():
            task.cancel()
            return Response(status_code=CLIENT_GONE)


def create_app(settings: Settings | None = None, service: GraspService | None = None) -> FastAPI:
    settings = settings or Settings.from_env()
    logging.basicConfig(level=settings.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    app = FastAPI(
        title="sscl-grasp",
        version="0.1.0",
        summary="6-DoF parallel-jaw grasps per object instance from RGB-D or point clouds (SSCL).",
        lifespan=_lifespan(settings, service),
    )
    app.add_middleware(LimitsAndMetrics, settings=settings)
    _add_error_handlers(app, settings)
    app.include_router(router)
    return app

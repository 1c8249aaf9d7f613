"""gRPC front end: the proto in openapi/grasp.proto, the same ``GraspService`` and validation.

Started by the HTTP process when ``SSCL_GRPC_PORT`` is set, or on its own:

    python -m service.grpc_server --port 50051

Messages are translated into the HTTP schemas (``clients.schemas``), so both transports validate
identically; errors map to INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED and DEADLINE_EXCEEDED.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging

import grpc
from pydantic import ValidationError

from clients.schemas import GraspRequest, GraspResponse, TargetRequest
from model.pipeline.observation import InvalidObservation
from service.core import GraspService, NotFound, ServiceBusy, Settings
from service.decoding import TooLarge
from service.grpc_gen import grasp_pb2, grasp_pb2_grpc

log = logging.getLogger("service.grpc")


def _fields(message) -> dict:
    """A message's fields by name, as the schema names them: every plain scalar (proto3 has no
    "unset" for those, so 0 is sent as 0) and each ``optional`` one only when it was set."""
    return {f.name: getattr(message, f.name) for f in message.DESCRIPTOR.fields if not f.has_presence or message.HasField(f.name)}


def request_from_proto(message: grasp_pb2.GraspRequest) -> GraspRequest:
    fields: dict = {}
    for name in ("depth", "color", "points", "points_format", "depth_format"):
        value = getattr(message, name)
        if value:
            fields[name] = value
    if message.HasField("intrinsics"):
        fields["intrinsics"] = _fields(message.intrinsics)
    if message.camera_pose:
        if len(message.camera_pose) != 16:
            raise InvalidObservation("camera_pose", f"needs 16 values (row-major 4x4), got {len(message.camera_pose)}")
        values = list(message.camera_pose)
        fields["camera_pose"] = [values[row * 4 : (row + 1) * 4] for row in range(4)]
    if message.HasField("workspace"):
        fields["workspace"] = {
            "lower": list(message.workspace.lower),
            "upper": list(message.workspace.upper),
            "frame": message.workspace.frame or "camera",
        }
    if message.HasField("options"):
        fields["options"] = _fields(message.options)
    return GraspRequest.model_validate(fields)


def response_to_proto(response: GraspResponse) -> grasp_pb2.GraspResponse:
    return grasp_pb2.GraspResponse(
        scene_id=response.scene_id,
        model_name=response.model.name,
        model_version=response.model.version,
        reason=response.reason or "",
        below_operating_point=response.below_operating_point,
        timings_ms=response.timings_ms,
        guard_dropped=response.guard_dropped,
        support_plane=None
        if response.support_plane is None
        else grasp_pb2.SupportPlane(
            normal=response.support_plane.normal,
            offset=response.support_plane.offset,
            source=response.support_plane.source,
            inlier_share=response.support_plane.inlier_share,
        ),
        instances=[
            grasp_pb2.Instance(
                id=i.id,
                point_count=i.point_count,
                centroid=i.centroid,
                bbox_lower=i.bbox.lower,
                bbox_upper=i.bbox.upper,
                confidence=i.confidence,
            )
            for i in response.instances
        ],
        grasps=[
            grasp_pb2.Grasp(
                instance_id=g.instance_id,
                score=g.score,
                collision_free_probability=g.collision_free_probability,
                graspable_probability=g.graspable_probability,
                width=g.width,
                depth=g.depth,
                height=g.height,
                translation=g.translation,
                rotation=[value for row in g.rotation for value in row],
                quaternion=g.quaternion,
                translation_base=g.translation_base or [],
                rotation_base=[value for row in g.rotation_base for value in row] if g.rotation_base else [],
                refined=g.refined,
                contacts=[value for point in g.contacts for value in (point or (float("nan"),) * 3)] if g.contacts else [],
                quality=g.quality,
                crosswise=g.crosswise,
                geometric=g.geometric,
            )
            for g in response.grasps
        ],
    )


class GraspServicer(grasp_pb2_grpc.GraspsServicer):
    def __init__(self, service: GraspService):
        self.service = service

    async def _guard(self, context: grpc.aio.ServicerContext, call):
        try:
            return await call()
        except InvalidObservation as error:
            status = grpc.StatusCode.RESOURCE_EXHAUSTED if isinstance(error, TooLarge) else grpc.StatusCode.INVALID_ARGUMENT
            await context.abort(status, json.dumps({"field": error.field, "problem": error.problem}))
        except ValidationError as error:
            await context.abort(grpc.StatusCode.INVALID_ARGUMENT, error.json(include_url=False, include_input=False, include_context=False))
        except NotFound as error:
            await context.abort(grpc.StatusCode.NOT_FOUND, json.dumps({"field": error.field, "problem": error.problem}))
        except ServiceBusy as error:
            await context.abort(grpc.StatusCode.RESOURCE_EXHAUSTED, f"{error}; retry after {error.retry_after} s")
        except TimeoutError:
            await context.abort(grpc.StatusCode.DEADLINE_EXCEEDED, "the request timed out")

    async def DetectGrasps(self, request, context):  # noqa: N802 (gRPC method name)
        async def call():
            response = await self.service.detect(request_from_proto(request))
            self.service.metrics.requests.labels("grpc:DetectGrasps", "OK").inc()
            return response_to_proto(response)

        return await self._guard(context, call)

    async def TargetGrasps(self, request, context):  # noqa: N802
        async def call():
            target = TargetRequest(
                scene_id=request.scene_id or None,
                pixel=tuple(request.pixel) if request.pixel else None,
                point=tuple(request.point) if request.point else None,
                scene=request_from_proto(request.scene) if request.HasField("scene") else None,
            )
            response = await self.service.target(request.instance or None, target)
            self.service.metrics.requests.labels("grpc:TargetGrasps", "OK").inc()
            return response_to_proto(response)

        return await self._guard(context, call)


class TokenInterceptor(grpc.aio.ServerInterceptor):
    """Refuses calls without the service's bearer token in the ``authorization`` metadata."""

    def __init__(self, settings: Settings):
        self.settings = settings

    async def intercept_service(self, continuation, details):
        metadata = dict(details.invocation_metadata or ())
        if self.settings.authorized(metadata.get("authorization")):
            return await continuation(details)
        return grpc.unary_unary_rpc_method_handler(self._refuse)

    @staticmethod
    async def _refuse(_request, context):
        problem = {"field": "authorization", "problem": "send metadata 'authorization: Bearer <token>' with the service's SSCL_API_TOKEN"}
        await context.abort(grpc.StatusCode.UNAUTHENTICATED, json.dumps(problem))


async def start_grpc_server(service: GraspService, host: str, port: int) -> tuple[grpc.aio.Server, int]:
    """Start serving; returns the server and the port it bound (``port`` 0 picks a free one)."""
    server = grpc.aio.server(
        interceptors=[TokenInterceptor(service.settings)],
        options=[
            ("grpc.max_receive_message_length", service.settings.max_body_bytes),
            ("grpc.max_send_message_length", service.settings.max_body_bytes),
        ],
    )
    grasp_pb2_grpc.add_GraspsServicer_to_server(GraspServicer(service), server)
    bound = server.add_insecure_port(f"{host}:{port}")
    await server.start()
    log.info("gRPC listening on %s:%d", host, bound)
    return server, bound


async def _serve(settings: Settings, port: int) -> None:
    service = GraspService(settings)
    service.warm_up()
    server, _ = await start_grpc_server(service, settings.host, port)
    await server.wait_for_termination()


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m service.grpc_server", description="Serve the grasp API over gRPC only.")
    parser.add_argument("--port", type=int, default=50051)
    args = parser.parse_args()
    settings = Settings.from_env()
    logging.basicConfig(level=settings.log_level.upper())
    asyncio.run(_serve(settings, args.port))


if __name__ == "__main__":
    main()

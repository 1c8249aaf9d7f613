# sscl-grasp beside the robot: `docker compose up -d` or `podman-compose up -d` (README: Container).
# Build the image first: docker build --build-arg TORCH_INDEX_URL=<PyTorch CPU wheel index> -t sscl-grasp .
services:
  sscl-grasp:
    image: sscl-grasp
    restart: unless-stopped
    ports:
      - "127.0.0.1:8000:8000"    # HTTP; publish on the robot network's address instead if the arm's computer is another host
      # - "127.0.0.1:50051:50051" # gRPC, with SSCL_GRPC_PORT below
    environment:
      SSCL_API_TOKEN: ${SSCL_API_TOKEN:?set SSCL_API_TOKEN, the bearer token clients send}
      SSCL_WEIGHTS: /weights/sscl.safetensors
      SSCL_WORKERS: "1"
      SSCL_TORCH_THREADS: "2"
      # SSCL_GRPC_PORT: "50051"
    volumes:
      - ./weights:/weights:ro      # your weights file; leave this and SSCL_WEIGHTS out to serve the bundled model
    read_only: true                # the service writes no state; /tmp holds transient uploads (PLY/PCD decoding)
    tmpfs:
      - /tmp
    stop_signal: SIGTERM
    stop_grace_period: 40s         # SIGTERM drains in-flight requests for up to SSCL_REQUEST_TIMEOUT_S (30 s)

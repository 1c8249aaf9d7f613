# A local stand-in for python:3.11-slim, for `make image-test` only (there is no registry here):
# Debian's python3.11 in a venv on PATH, on an mmdebstrap base, with the host's CA certificates
# (this network re-signs HTTPS). Never publish it.
FROM localhost/sscl-base:bookworm
COPY host-ca-certificates.crt /usr/local/share/ca-certificates/host-ca-certificates.crt
RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.11 python3.11-venv \
 && update-ca-certificates \
 && python3.11 -m venv /usr/local/python \
 && rm -rf /var/lib/apt/lists/*
ENV PATH=/usr/local/python/bin:$PATH

# The image of the Kubernetes recipes: sheen with the Vulkan loader and Mesa's lavapipe.
# Build sheen first (cargo build --release), then, from the repository's root:
#   docker build -f deploy/kubernetes/Dockerfile -t registry.example.com/sheen:latest .
# On NVIDIA nodes the container toolkit adds the GPU's Vulkan driver at run time.
FROM debian:12-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers \
 && rm -rf /var/lib/apt/lists/*
COPY target/release/sheen /usr/local/bin/sheen
ENTRYPOINT ["/usr/local/bin/sheen"]

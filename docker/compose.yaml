# N stub servers and one trainer that drives them over the network.
#   docker compose -f docker/compose.yaml up --build
# Scale by adding stubs and matching --server arguments.
#
# The `rcssserver3d` profile adds the real upstream rcssserver3d 0.7.3, built from its public
# release source by docker/rcssserver3d.Dockerfile (needs internet access while it builds),
# and a trainer that drives it. The image starts the server in sync mode with real time off
# and trial rules for a lone robot; RCSS_MODE=realtime and RCSS_RULES=standard (in the shell
# that runs compose) select the stock timing and rules instead (see docker/README.md):
#   docker compose -f docker/compose.yaml --profile rcssserver3d build
#   docker compose -f docker/compose.yaml --profile rcssserver3d up rcssserver3d trainer-rcssserver3d
# (`--profile rcssserver3d up` without service names starts the stub services as well.)
name: tfswalk
services:
  stub1:
    build: {context: .., dockerfile: docker/Dockerfile}
    image: tfswalk:latest
    command: ["stub", "--host", "0.0.0.0", "--agent-port", "3100", "--monitor-port", "3200"]
  stub2:
    image: tfswalk:latest
    depends_on: [stub1]
    command: ["stub", "--host", "0.0.0.0", "--agent-port", "3100", "--monitor-port", "3200"]
  trainer:
    image: tfswalk:latest
    depends_on: [stub1, stub2]
    volumes: ["../runs:/home/tfswalk/runs"]
    command: ["train", "--server", "stub1:3100:3200", "--server", "stub2:3100:3200", "--out", "runs/compose"]
  rcssserver3d:
    profiles: ["rcssserver3d"]
    build: {context: .., dockerfile: docker/rcssserver3d.Dockerfile}
    image: tfswalk-rcssserver3d:0.7.3
    environment:
      RCSS_MODE: ${RCSS_MODE:-sync}
      RCSS_RULES: ${RCSS_RULES:-trial}
  trainer-rcssserver3d:
    profiles: ["rcssserver3d"]
    image: tfswalk:latest
    depends_on: [rcssserver3d]
    volumes: ["../runs:/home/tfswalk/runs"]
    command: ["train", "--server", "rcssserver3d:3100:3200", "--out", "runs/rcssserver3d"]

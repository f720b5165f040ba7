# N stub servers and one trainer that drives them over the network.
#   docker compose -f docker/compose.yaml up --build
# Scale by adding stubs and matching --server arguments. To train against an rcssserver3d
# image you provide instead, set RCSSSERVER3D_IMAGE and use the `rcssserver3d` profile:
#   RCSSSERVER3D_IMAGE=my/rcssserver3d:0.7.3 docker compose -f docker/compose.yaml --profile rcssserver3d up
# (its script must set sync mode on and real time off; see README "Running against a real rcssserver3d").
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
    image: ${RCSSSERVER3D_IMAGE:?set RCSSSERVER3D_IMAGE to an rcssserver3d image you provide}
  trainer-rcssserver3d:
    profiles: ["rcssserver3d"]
    image: tfswalk:latest
    depends_on: [rcssserver3d]
    volumes: ["../runs:/home/tfswalk/runs"]
    command: ["train", "--server", "rcssserver3d:3100:3200", "--out", "runs/rcssserver3d"]

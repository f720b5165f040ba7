format: tfswalk-results/1
config:
  train:
    generations: 28
    population: 100
    seed: 1
    optimizer: ga
    trial: paper
    trial_duration_s: null
    repeats: 1
    jitter_xy_mm: 5.0
    jitter_heading_deg: 0.5
    final_repeats: 10
    final_candidates: 10
    workers: null
    servers: []
    real_servers: 0
    rcssserver3d: null
    template: /work/main/agent/gait/starter.yaml
    elite_count: 2
    crossover_fraction: 0.8
    mutation_rate: 0.06
    scaling: shift
    robot_type: 0
    stub_timestep_s: null
    stub_physics:
    - contact_law=fds
    physics_variants: []
    engine: inprocess

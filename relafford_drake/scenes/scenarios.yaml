# Named scenarios for `relafford run --scenario NAME`. Fields: relafford_drake/scenes/scenario.py.
# Shared parts use YAML anchors.

base: &base
  random_seed: 0
  renderer: vtk
  plant_config:
    time_step: 0.002
    discrete_contact_approximation: sap

microwave:
  <<: *base
  instruction: open the microwave door
  object: microwave

# The depth camera as it is (noise, dropouts; scenes/depth_sensor.py), and with the
# ground-truth-free segmenter as well.
microwave_noisy:
  <<: *base
  instruction: open the microwave door
  object: microwave
  depth_noise:
    enabled: true

microwave_noisy_geometric:
  <<: *base
  instruction: open the microwave door
  object: microwave
  depth_noise:
    enabled: true
  perception:
    segmenter: geometric

microwave_disturbed:
  <<: *base
  instruction: open the microwave door
  object: microwave
  disturbance:
    delay: 1.0
    distance: 0.08
    direction: [0.0, 1.0, 0.0]
    duration: 0.25

microwave_disturbed_no_replanning:
  <<: *base
  instruction: open the microwave door
  object: microwave
  replanner:
    enabled: false
  disturbance:
    delay: 1.0
    distance: 0.08
    direction: [0.0, 1.0, 0.0]
    duration: 0.25

# The closed-loop benchmark's disturbance (bench/ablation.py): early in the motion, the base
# under the object moves it 5-15 cm and turns it 10-25 degrees, drawn from the seed.
moved_base:
  <<: *base
  instruction: open the microwave door
  object: microwave
  disturbance:
    mode: base
    randomize: true
    delay: 0.3
    duration: 0.5
    distance_range: [0.05, 0.15]
    turn_range_deg: [10.0, 25.0]

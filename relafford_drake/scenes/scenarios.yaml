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

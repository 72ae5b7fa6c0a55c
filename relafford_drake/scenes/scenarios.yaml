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
# under the object moves it 5-15 cm and turns it 10-25 degrees, drawn from the seed, in 1 s
# (up to 0.4 m/s at the handle). In 0.5 s (up to 0.75 m/s) the held cup tears on some seeds
# even with the compliant arm: that measures the cup, not the loop (docs/limits.md).
moved_base:
  <<: *base
  instruction: open the microwave door
  object: microwave
  disturbance:
    mode: base
    randomize: true
    delay: 0.3
    duration: 1.0
    distance_range: [0.05, 0.15]
    turn_range_deg: [10.0, 25.0]

# The rigid tasks (scenes/cubes.py; `relafford run --task NAME`): ManiSkill3's PickCube,
# StackCube and PushCube with the Panda's fingers. The static camera looks at the cubes'
# workspace from the front-right, facing the robot, so that the hand behind a pushed cube
# does not hide it and PickCube's highest goals stay in view.
cube_base: &cube_base
  <<: *base
  max_sim_time: 25.0
  cameras:
    static_camera:
      parent: world
      position: [1.05, -0.45, 0.6]
      target: [0.5, 0.0, 0.1]
      width: 640
      height: 480
      fov_y_deg: 50.0
      fps: 10.0

pick_cube:
  <<: *cube_base
  task: pick_cube
  instruction: pick up the red cube and lift it to the target

stack_cube:
  <<: *cube_base
  task: stack_cube
  instruction: stack the red cube on the green one

push_cube:
  <<: *cube_base
  task: push_cube
  instruction: push the cube to the goal

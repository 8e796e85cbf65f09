# A person stands beside the UR10e working at a bench with both hands, reaching into the
# robot's workspace every 6 s. Keys: docs/formats.md (## Scenario files); walkthrough: docs/simulator.md.
schema: 1
name: work_beside
description: Work at a bench beside the robot, reaching into its workspace now and then.
fps: 30
duration: 10.0          # s -> 300 frames
seed: 3

cameras:
  # D435-like depth cameras in opposite corners of the cell (one behind the approaching person,
  # one behind the robot, so that each sees what the other cannot), 2.2-2.3 m up.
  - name: cam_left
    width: 848
    height: 480
    fx: 424.0
    fy: 424.0
    cx: 424.0
    cy: 240.0
    depth_scale: 0.001
    T_world_camera: {look_at: {eye: [2.4, 1.9, 2.2], target: [0.3, 0.0, 0.9]}}
    noise: {subpixel: 0.08, baseline: 0.05, sigma_px: 0.3, min_range: 0.2, max_range: 6.0}
    simulation: {depth_noise: true, lateral_noise: true, max_grazing_deg: 80, shadow: true,
                 dropout: 0.0, time_offset: 0.0}
  - name: cam_right
    width: 848
    height: 480
    fx: 424.0
    fy: 424.0
    cx: 424.0
    cy: 240.0
    depth_scale: 0.001
    T_world_camera: {look_at: {eye: [-1.3, -1.7, 2.3], target: [0.9, 0.3, 0.9]}}
    noise: {subpixel: 0.08, baseline: 0.05, sigma_px: 0.3, min_range: 0.2, max_range: 6.0}
    simulation: {depth_noise: true, lateral_noise: true, max_grazing_deg: 80, shadow: true,
                 dropout: 0.0, time_offset: 0.0}

robot:
  urdf: ../robots/ur10e/ur10e.urdf      # relative to this file
  T_world_base: {translation: [0.0, 0.0, 0.75]}   # on a 0.75 m pedestal
  joint_sigma: 1.0e-4                   # rad, encoder uncertainty (rig) and recorded noise
  joint_noise: true
  joint_rate: 0                         # Hz; 0 = one joint sample per frame
  speed: v1
  speeds: {v1: 0.15, v2: 0.3, v3: 0.6}  # fractions of the URDF joint velocity limits
  dwell: 0.4                            # s at each waypoint
  loop: true
  waypoints_deg:                        # shoulder_pan, shoulder_lift, elbow, wrist_1..3
    - [0, -100, 100, -90, -90, 0]
    - [35, -70, 95, -115, -90, 20]
    - [-30, -80, 110, -120, -90, -20]
    - [10, -60, 80, -110, -90, 0]

cell:
  - {name: floor, type: plane}
  - {name: back_wall, type: box, size: [0.1, 5.0, 2.5], pose: {translation: [-1.55, 0.0, 1.25]}}
  - {name: pedestal, type: box, size: [0.5, 0.5, 0.75], pose: {translation: [0.0, 0.0, 0.375]}}
  - {name: table, type: box, size: [0.6, 1.0, 0.75], pose: {translation: [1.0, 0.95, 0.375]}}
  - {name: bin, type: cylinder, radius: 0.25, length: 0.9, pose: {translation: [-0.9, 1.3, 0.45]}}
  - {name: crate, type: box, size: [0.6, 0.6, 0.6], pose: {translation: [-0.9, -1.3, 0.3], rpy_deg: [0, 0, 20]}}

human:
  motion: work_beside
  stature: 1.68
  stand: [0.4, 0.95]
  facing_deg: 0                 # faces the bench (+x); the robot is on the right
  reach_target: [0.45, 0.35, 1.1]
  hand: right
  work_period: 3.0
  reach_every: 6.0
  start_time: 0.5
  reach_time: 1.2
  hold_time: 0.8
  withdraw_time: 1.2

detections:
  openpose_2d: true
  sigma_px: 1.5
  confidence_mean: 0.8
  confidence_sigma: 0.08
  miss_probability: 0.02
  false_people_rate: 0.1
  openpose_3d: true
  sigma_3d: 0.01
  min_views_3d: 2

# sepmon rig (docs/formats.md, section rig.yaml)
schema: 1
fps: 30
pose_model: BODY_25
cameras:
  - name: cam_left
    width: 848
    height: 480
    fx: 424
    fy: 424
    cx: 424
    cy: 240
    depth_scale: 0.001
    T_world_camera: {matrix: [[-0.6709133239691263, 0.30936120303814624, -0.673922070995964, 2.4], [0.7415357791237712, 0.2798982313202275, -0.609739016615396, 1.9], [0, -0.9088193583757993, -0.4171898534736921, 2.2], [0, 0, 0, 1]]}
    noise: {subpixel: 0.08, baseline: 0.05, sigma_px: 0.3, min_range: 0.2, max_range: 6}
  - name: cam_right
    width: 848
    height: 480
    fx: 424
    fy: 424
    cx: 424
    cy: 240
    depth_scale: 0.001
    T_world_camera: {matrix: [[0.6726727939963124, -0.31521923175632294, 0.6694386813952031, -1.3], [-0.7399400733959438, -0.28656293796029353, 0.6085806194501846, -1.7], [0, -0.9047201327032127, -0.4260064336151292, 2.3], [0, 0, 0, 1]]}
    noise: {subpixel: 0.08, baseline: 0.05, sigma_px: 0.3, min_range: 0.2, max_range: 6}
robot:
  urdf: robots/ur10e/ur10e.urdf
  T_world_base: {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.75], [0, 0, 0, 1]]}
  joint_sigma: 1e-04

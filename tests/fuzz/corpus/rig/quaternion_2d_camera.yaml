fps: 15
pose_model: COCO
cameras:
  - name: top
    width: 640
    height: 480
    fx: 600
    fy: 601
    cx: 320
    cy: 240
    distortion: [0.1, -0.05, 0.001, 0.002, 0.01]
    has_depth: false
    T_world_camera: {translation: [0, 0, 3], quaternion: [0, 1, 0, 0]}
robot:
  urdf: robots/ur10e/ur10e.urdf
  T_world_base: {translation: [0, 0, 0.75], quaternion: [1, 0, 0, 0]}
  package_path: [robots]
  joint_sigma: 2.0e-4

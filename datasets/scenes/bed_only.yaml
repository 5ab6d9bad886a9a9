# A minimal scene: the AWS bed in a 6 x 5 m room (the full bedroom arrives with the simulator).
name: bed_only
room: {min: [-3.0, -2.5], max: [3.0, 2.5], wall_height_m: 2.5}
objects:
  - {id: bed, label: bed, mesh: meshes/aws_Bed_01/aws_Bed_01_visual.DAE, xyz: [0.5, 0.0, 0.0], yaw_rad: 0.0, scale: 1.0, cluster: bed}
robot: {config: robot/config/wam_diffdrive.yaml, start: [-2.2, -1.8, -0.9], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}

# Bedroom (paper §7, scene 2): a bed, a reading desk with its chair (one cluster) and a pair of
# nightstands (one cluster), AWS RoboMaker small-house furniture. Units: metres, radians.
name: bedroom
room: {min: [-5.5, -4.5], max: [5.5, 4.5], wall_height_m: 2.5}
objects:
  - {id: bed, label: bed, mesh: meshes/aws_Bed_01/aws_Bed_01_visual.DAE, xyz: [-1.6, 0.4, 0.0], yaw_rad: 0.0, cluster: bed}
  - {id: desk, label: desk, mesh: meshes/aws_ReadingDesk_01/aws_ReadingDesk_01_visual.DAE, xyz: [3.1, 2.0, 0.0], yaw_rad: 0.0, cluster: desk}
  - {id: desk_chair, label: chair, mesh: meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: [2.55, 2.0, 0.0], yaw_rad: 1.5707963, cluster: desk}
  - {id: nightstand_1, label: nightstand, mesh: meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [2.0, -2.3, 0.0], yaw_rad: 0.0, cluster: nightstands}
  - {id: nightstand_2, label: nightstand, mesh: meshes/aws_NightStand_01/aws_NightStand_01_visual.DAE, xyz: [2.98, -2.3, 0.0], yaw_rad: 0.0, cluster: nightstands}
robot: {config: robot/config/wam_diffdrive.yaml, start: [1.6, -0.2, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}

# Living room (paper §7, scene 3): a dining table with three chairs (one cluster), a coffee
# table with a vase on it (one cluster) and an L-shaped sofa: cluttered, little free space
# between the groups (the observation loops pass close to the other furniture). The room is
# 12 x 10 m so that every group's observation loop stays inside the walls (in a 9 x 8 m room
# the sofa's loop, either method's, ran through the wall behind it).
# AWS RoboMaker small-house furniture. Units: metres, radians.
name: living_room
room: {min: [-6.0, -5.0], max: [6.0, 5.0], wall_height_m: 2.5}
objects:
  - {id: dining_table, label: table, mesh: meshes/aws_KitchenTable_01/aws_KitchenTable_01_visual.DAE, xyz: [-2.0, 1.4, 0.0], yaw_rad: 0.0, cluster: dining}
  - {id: chair_1, label: chair, mesh: meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: [-2.62, 0.95, 0.0], yaw_rad: 0.0, cluster: dining}
  - {id: chair_2, label: chair, mesh: meshes/aws_ChairA_01/aws_ChairA_01_visual.DAE, xyz: [-2.62, 1.85, 0.0], yaw_rad: 0.0, cluster: dining}
  - {id: chair_3, label: chair, mesh: meshes/aws_ChairD_01/aws_ChairD_01_visual.DAE, xyz: [-1.35, 1.4, 0.0], yaw_rad: 3.1415927, cluster: dining}
  - {id: coffee_table, label: coffee_table, mesh: meshes/aws_CoffeeTable_01/aws_CoffeeTable_01_visual.DAE, xyz: [1.0, -2.0, 0.0], yaw_rad: 0.0, cluster: coffee}
  - {id: vase, label: vase, mesh: meshes/aws_Vase_01/aws_Vase_01_visual.DAE, xyz: [1.25, -2.0, 0.322], yaw_rad: 0.0, cluster: coffee}
  - {id: sofa, label: sofa, mesh: meshes/aws_SofaC_01/aws_SofaC_01_visual.DAE, xyz: [2.3, 1.6, 0.0], yaw_rad: 0.0, cluster: sofa}
robot: {config: robot/config/wam_diffdrive.yaml, start: [-0.2, -0.3, 0.0], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}

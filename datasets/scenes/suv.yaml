# SUV (paper §7, scene 1): the Gazebo SUV model in open space (its SDF places the OBJ with
# scale 0.06 and yaw -pi/2). Units: metres, radians.
name: suv
room: {min: [-8.0, -7.0], max: [8.0, 7.0], wall_height_m: 2.5}
objects:
  - {id: suv, label: car, mesh: meshes/gazebo_suv/suv.obj, xyz: [0.0, 0.0, 0.0], yaw_rad: -1.5707963, scale: 0.06, cluster: suv}
robot: {config: robot/config/wam_diffdrive.yaml, start: [-5.5, -5.0, 0.7], joints: [1.5707963, 0, 0, 0.3, 0, 0, 0]}

# Follow the path Mech-Vision project 3 plans (5 waypoints, Vision Move 3rd) and switch the
# suction-cup outputs of its DO list (106) at the Vision Move waypoint.
arcsmm: 1
name: follow_vision_path
kind: vision_path
cycles: 2
vision_system: {host: 192.168.10.20, port: 50000}
vision:
  project_id: 3
  send_pose: predefined_jps
  predefined_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  path_pose: joints
  do_list: {block_num: 4}
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  blend_mm: 10
  gripper: {do: 2, settle_s: 0.2}
on_error: {policy: halt}

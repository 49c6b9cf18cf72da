# Mech-Vision project 3's path with Vision Move planning data (111), as tool poses.
arcsmm: 1
name: follow_vision_plan
kind: vision_plan
vision_system: {host: 192.168.10.20}
vision:
  project_id: 3
  send_pose: current_position
  path_pose: tool_pose
  notify: false
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  place_jps_deg: [90.0, -10.0, 85.0, 5.0, 90.0, 0.0]
  tcp_offset_mm_deg: [0.0, 0.0, 120.0, 0.0, 0.0, 0.0]
  gripper: {do: 0}
